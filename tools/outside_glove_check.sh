#!/bin/bash
# Leave-one-user-out through the documented path on tools/outside_glove.py's recordings:
# import csv (--contacts when the glove has FSRs, --no-release for --hold data),
# then per user: train on the other three, recognise the user, evaluate against the truth
# TextGrids in recorded time. Prints per-user and overall accuracy and boundary medians.
#   tools/outside_glove_check.sh DIR [train options...]     (DIR from outside_glove.py)
# GRASPLAB names the binary (default: grasplab on PATH). Needs python3 and sqlite3 (the
# split is set per fold in the session database, as the app or `import --split` would).
set -euo pipefail
D=$(cd "$1" && pwd); shift
G=${GRASPLAB:-grasplab}
classes=$(python3 -c "import csv,sys; print(','.join(sorted({g for r in csv.DictReader(open(sys.argv[1])) for g in r['transcription'].split()})))" "$D/labels.csv")
labels=()
if grep -q fsr_ "$D/cg22.json"; then labels+=(--contacts); fi
# Reach-and-hold recordings (--hold) have no release in their truth.
if ! grep -qs '"RLS"' "$D"/truth/*.TextGrid; then labels+=(--no-release); fi
rm -rf "$D/sess"
"$G" import csv --mapping "$D/cg22_map.json" --session "$D/sess" --new-session --manifest "$D/labels.csv" \
    "${labels[@]}" --classes "$classes" > "$D/import.log" 2>&1
for u in P1 P2 P3 P4; do
  f="$D/fold_$u"; rm -rf "$f"; cp -r "$D/sess" "$f"
  sqlite3 "$f/session.sqlite" "update split set part = case when demo in (select id from demonstrations where user='$u') then 1 else 0 end"
  "$G" train --session "$f" --name m "$@" > "$f/train.log" 2>&1
  "$G" recognize --session "$f" --models m > "$f/recognize.log" 2>&1
  "$G" evaluate --session "$f" --models m --reference "$D/truth" --tier truth --json 2> "$f/evaluate.err" > "$f/evaluate.json"
done
python3 - "$D" <<'PY'
import json, sys
D = sys.argv[1]; T = dict(h=0, s=0, d=0, i=0, n=0)
for u in ["P1", "P2", "P3", "P4"]:
    j = json.load(open(f"{D}/fold_{u}/evaluate.json")); c = j["counts"]; g = j["grasp_boundaries"]
    for k in T: T[k] += c[k]
    print(f"{u}: Acc {100*(c['h']-c['i'])/c['n']:.1f}% [H={c['h']}, S={c['s']}, D={c['d']}, I={c['i']}, N={c['n']}]"
          f"; grasp start median {g['start_median_ms']:.0f} ms, end median {g['end_median_ms']:.0f} ms")
print(f"all: Acc {100*(T['h']-T['i'])/T['n']:.1f}% [H={T['h']}, S={T['s']}, D={T['d']}, I={T['i']}, N={T['n']}]")
PY
