#!/usr/bin/env python3
"""Recordings of a glove grasplab's simulator never made, to check the default path.

A 22-sensor CyberGlove whose vendor software exports calibrated angles in radians, with
five fingertip FSRs read as 10-bit ADC counts (resting at 60-300 counts: the glove presses
them). Four users whose hands differ (an offset per joint, a gain, their own way of holding
each object), sampled at 100, 90, 60 and 120 Hz; user P2 behind a driver that pauses
0.2-0.8 s every 1-3 s; user P3's pinkie FSR dead (reads 0). Each recording is one task of
three grasps (reach, close, hold 1.5-3 s, release, rest), or with --hold one grasp held
until the recording stops. Objects: bottle, ball, card, pen, can, apple (can is a bottle
without the pinkie, apple a smaller ball: near neighbours on purpose).

Written from scratch in plain Python, not from grasplab's simulator: its motion model,
noise and contacts are its own. It writes what a user would have and write:
  OUT/rec/*.csv            the recordings (header, epoch seconds, radians, counts)
  OUT/labels.csv           the labels manifest (file, user, transcription, split, demo)
  OUT/truth/*.TextGrid     the truth in recorded time (grasp from the first contact)
  OUT/cg22.json            the profile, edited from assets/profiles/cyberglove22.json
  OUT/cg22_map.json        the mapping
Then: grasplab import csv --mapping OUT/cg22_map.json --session S --new-session
      --manifest OUT/labels.csv [--contacts | --no-release] --classes bottle,ball,...
and score against the truth with evaluate --reference OUT/truth --tier truth.
tools/outside_glove_check.sh runs that, leaving each user out in turn.

Usage: outside_glove.py [--seed N] [--out DIR] [--no-fsr] [--hold] [--offset-sd DEG]
                        [--classes N] [--tasks N] [--no-dead] [--grasps N]
"""
import argparse, json, math, os, random

ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--out", default="outside_glove")
ap.add_argument("--no-fsr", action="store_true", help="no pressure sensors (bend sensors only)")
ap.add_argument("--hold", action="store_true", help="one grasp per file, held until the recording stops")
ap.add_argument("--offset-sd", type=float, default=8.0, help="spread of the users' offsets per joint (deg)")
ap.add_argument("--classes", type=int, default=4, help="how many of the six objects")
ap.add_argument("--tasks", type=int, default=12, help="recordings per user")
ap.add_argument("--no-dead", action="store_true", help="P3's pinkie FSR works")
ap.add_argument("--grasps", type=int, default=3, help="grasps per recording (each with its release)")
ap.add_argument("--packet-stamps", type=int, default=1,
                help="P2's logger stamps each packet of N rows with the last row's arrival time, to 1 ms")
ap.add_argument("--rates", default="100,90,60,120", help="the four users' sampling rates in Hz, comma-separated")
args = ap.parse_args()
seed, out = args.seed, args.out
R = random.Random(seed)
NOFSR, HOLD, OFFSD, NCLS = args.no_fsr, args.hold, args.offset_sd, args.classes
J = ["thumb_tmj","thumb_mpj","thumb_ij","thumb_abduction","index_mpj","index_pij","index_dij",
     "middle_mpj","middle_pij","middle_dij","index_middle_abduction","ring_mpj","ring_pij","ring_dij",
     "middle_ring_abduction","pinkie_mpj","pinkie_pij","pinkie_dij","ring_pinkie_abduction","palm_arch",
     "wrist_pitch","wrist_yaw"]
FSR = ["fsr_thumb","fsr_index","fsr_middle","fsr_ring","fsr_pinkie"]
def posture(th, fingers, abd, arch, wrist=(0,0)):
    p = dict(zip(["thumb_tmj","thumb_mpj","thumb_ij","thumb_abduction"], th))
    for f,(m,pi,d) in zip(["index","middle","ring","pinkie"], fingers):
        p[f+"_mpj"], p[f+"_pij"], p[f+"_dij"] = m, pi, d
    p["index_middle_abduction"], p["middle_ring_abduction"], p["ring_pinkie_abduction"] = abd
    p["palm_arch"] = arch; p["wrist_pitch"], p["wrist_yaw"] = wrist
    return [p[j] for j in J]
REST = posture((20,10,10,30), [(15,20,10)]*4, (10,10,10), 5)
OPEN = posture((35,0,0,55), [(0,5,0)]*4, (18,18,18), 0)
G = {
 "bottle": (posture((45,25,20,50), [(45,50,25),(48,52,27),(50,55,28),(52,55,30)], (4,4,5), 15), [1,1,1,1,1]),
 "ball":   (posture((50,20,15,55), [(35,40,25),(38,42,25),(40,45,28),(42,48,30)], (18,17,18), 25), [1,1,1,1,1]),
 "card":   (posture((10,20,25,10), [(55,70,40),(70,80,45),(72,82,45),(75,85,48)], (3,3,4), 10), [1,0,0,0,0]),
 "pen":    (posture((50,25,25,45), [(40,45,20),(45,50,25),(60,70,35),(65,75,40)], (5,5,6), 15), [1,1,1,0,0]),
}
G["can"] = (posture((42,22,18,48), [(50,55,28),(52,58,30),(55,60,30),(56,60,32)], (3,3,4), 12), [1,1,1,1,0])
G["apple"] = (posture((48,18,14,52), [(30,35,20),(33,38,22),(36,40,24),(38,44,26)], (15,15,16), 22), [1,1,1,1,1])
CLASSES = ["bottle","ball","card","pen","can","apple"][:NCLS]

def write_textgrid(path, segs):
    """A Praat TextGrid (long format) with one interval tier named truth."""
    xmax = segs[-1][2]
    s = ['File type = "ooTextFile"', 'Object class = "TextGrid"', '', 'xmin = 0', f'xmax = {xmax}',
         'tiers? <exists>', 'size = 1', 'item []:', '    item [1]:', '        class = "IntervalTier"',
         '        name = "truth"', '        xmin = 0', f'        xmax = {xmax}', f'        intervals: size = {len(segs)}']
    for i, (n, a, b) in enumerate(segs):
        s += [f'        intervals [{i+1}]:', f'            xmin = {a}', f'            xmax = {b}', f'            text = "{n}"']
    open(path, "w").write("\n".join(s) + "\n")
def smooth(a, b, u):  # minimum jerk
    u = min(max(u,0.0),1.0); s = u**3*(10-15*u+6*u*u)
    return [x+(y-x)*s for x,y in zip(a,b)]
users = []
rates = [float(r) for r in args.rates.split(",")]
if len(rates) != 4 or min(rates) <= 0: ap.error("--rates needs four positive rates")
for k in range(4):
    users.append(dict(id=f"P{k+1}", off=[R.gauss(0,OFFSD) for _ in J], scale=R.uniform(0.85,1.15),
                      rate=rates[k], gaps=(k==1), dead=(4 if k==2 and not args.no_dead else None),
                      base=[R.uniform(60,300) for _ in FSR], style={c:[R.gauss(0,4) for _ in J] for c in CLASSES}))
os.makedirs(out+"/rec", exist_ok=True); os.makedirs(out+"/truth", exist_ok=True)
man = open(out+"/labels.csv","w"); man.write("file,user,transcription,split,demo\n")
for u in users:
    for task in range(args.tasks):
        demo = f"{u['id'].lower()}_task{task+1:02d}"
        classes = [R.choice(CLASSES) for _ in range(1 if HOLD else args.grasps)]
        # the timeline: keyframes (time, posture) and contact intervals per finger
        segs = []; tnow = R.uniform(0.8,1.5); keys=[(0.0,REST)]; keys.append((tnow,REST)); contacts=[]; lab=[]
        for c in classes:
            tgt, touch = G[c]
            trial = [g + u['style'][c][i] + R.gauss(0,3) for i,g in enumerate(tgt)]
            reach = R.uniform(0.5,0.9); close = R.uniform(0.3,0.6); hold = R.uniform(1.5,3.0)
            rel = R.uniform(0.3,0.5); back = R.uniform(0.4,0.7); restt = R.uniform(0.8,1.8)
            t0 = tnow; keys.append((t0+reach, OPEN)); keys.append((t0+reach+close, trial))
            tc = t0+reach+close*0.9
            th = t0+reach+close+hold
            keys.append((th, [x+R.gauss(0,1) for x in trial])); keys.append((th+rel, OPEN)); keys.append((th+rel+back, REST))
            tr = th + rel*0.15
            contacts.append((tc, tr, touch, [R.uniform(0.45,0.9) for _ in FSR]))
            lab.append(("SIL" if not lab else "GARBAGE", lab[-1][2] if lab else 0.0, tc)); lab.append((c, tc, tr)); lab.append(("RLS", tr, th+rel))
            tnow = th+rel+back+restt; keys.append((tnow, REST))
            if HOLD:
                keys = keys[:-3]; lab = lab[:-2]; lab.append((c, tc, th)); tnow = th
                break
        if not HOLD: lab.append(("SIL", lab[-1][2], tnow))
        # sample times: jittered, with driver pauses for the gappy user
        period = 1.0/u['rate']; times=[]; t=0.0; nextpause = R.uniform(1,3)
        while t < tnow:
            times.append(t); t += period*(1+R.gauss(0,0.03))
            if u['gaps'] and t > nextpause:
                t += R.uniform(0.2,0.8); nextpause = t + R.uniform(1,3)
        clock0 = 1734790000.0 + R.uniform(0,1e5)
        rows=[]
        def at(t):
            for (ta,pa),(tb,pb) in zip(keys, keys[1:]):
                if ta <= t <= tb: return smooth(pa,pb,(t-ta)/max(tb-ta,1e-9))
            return keys[-1][1]
        drift = R.uniform(-0.5,0.5)
        for t in times:
            p = at(t)
            ang = []
            for i,j in enumerate(J):
                v = REST[i] + (p[i]-REST[i])*u['scale'] + u['off'][i] + R.gauss(0,0.5)
                if j.startswith("wrist"): v += 8*math.sin(2*math.pi*0.3*t) + R.gauss(0,1.5)
                ang.append(math.radians(v))
            fs=[]
            for f in range(5):
                b = u['base'][f] + drift*t + R.gauss(0,4)
                for (tc,tr,touch,lev) in contacts:
                    if touch[f] and tc-0.05 <= t <= tr+0.08:
                        rise = min(1,(t-tc+0.05)/0.12); fall = min(1,(tr+0.08-t)/0.08)
                        b += (1023-u['base'][f])*lev[f]*max(0,min(rise,fall))*(1+0.05*math.sin(7*t)) + R.gauss(0,10)
                if u['dead'] == f: b = 0.0
                fs.append(int(max(0,min(1023,round(b)))))
            rows.append([f"{clock0+t:.4f}"]+[f"{a:.5f}" for a in ang]+([] if NOFSR else fs))
        if u['id'] == "P2" and args.packet_stamps > 1:
            k = args.packet_stamps
            for i in range(len(rows)):
                rows[i][0] = f"{float(rows[min(i - i % k + k - 1, len(rows) - 1)][0]):.3f}"
        with open(f"{out}/rec/{demo}.csv","w") as fh:
            fh.write("timestamp,"+",".join(J+([] if NOFSR else FSR))+"\n")
            for r in rows: fh.write(",".join(map(str,r))+"\n")
        write_textgrid(f"{out}/truth/{demo}.TextGrid", lab)
        man.write(f"rec/{demo}.csv,{u['id']},{' '.join(classes)},{'train' if task%2==0 else 'test'},{demo}\n")
man.close()

# The profile and mapping a user writes for this export, from the shipped 22-sensor one.
here = os.path.dirname(os.path.abspath(__file__))
p = json.load(open(os.path.join(here, "..", "assets", "profiles", "cyberglove22.json")))
p["name"] = "cg22"
p["description"] = "CyberGlove 22 exported by its vendor software in radians" + ("" if NOFSR else ", with 5 fingertip FSRs (10-bit ADC)")
p["frame_rate_hz"] = 100.0
for c in p["channels"]:
    c["raw_unit"] = "rad"; c["raw_range"] = [-1.0, 2.5]
    c.pop("nominal_gain", None); c.pop("nominal_zero", None)
if not NOFSR:
    for f in ["thumb", "index", "middle", "ring", "pinkie"]:
        p["channels"].append({"name": f"fsr_{f}", "kind": "pressure", "unit": "fraction", "raw_range": [0, 1023],
                              "used": True, "place": {"type": "pad", "anchor": f"{f}_tip"}})
json.dump(p, open(f"{out}/cg22.json", "w"), indent=1)
m = {"profile": "cg22", "profile_file": "cg22.json", "delimiter": ",", "header": True,
     "time": {"column": "timestamp", "unit": "seconds"},
     "columns": [{"column": c["name"], "channel": c["name"]} for c in p["channels"]]}
json.dump(m, open(f"{out}/cg22_map.json", "w"), indent=1)
print("wrote", out)
