//! Mutation fuzzing of every reader (project issue 6, item 3).
//!
//! Each reader gets the seed files of its folder in `tests/fuzz_corpus/` and
//! then, until its share of the time budget is spent, inputs made from them by
//! truncation, bit flips, splices of two seeds, repeated chunks, byte
//! overwrites with hostile integers and insertions of hostile tokens (huge
//! counts, NaN, deep brackets). Every input is run under `catch_unwind`; an
//! input that panics is written under the target dir's `tmp/fuzz_crashes/`.
//! For every input the harness also checks that the reader
//! - returns an error that names the input (every reader's errors name the file),
//! - allocates at most [`ALLOC_FACTOR`] times the input's size plus
//!   [`ALLOC_SLACK`] (measured by a counting allocator, per thread), so no
//!   header can make it allocate without bound.
//!
//! Budget: `GRASPLAB_FUZZ_SECS` seconds in all (default 60), shared equally by
//! the readers; `GRASPLAB_FUZZ_SEED` picks the mutation stream (default 1).
//! The per-reader counts are printed on stderr (visible without
//! `--nocapture` only when the test fails, hence also) written to
//! `<target>/tmp/fuzz_readers_summary.txt`.
//!
//! `cargo test --locked --test fuzz_readers -- --ignored regenerate_corpus`
//! rewrites the generated part of the corpus (HTK parameter files, the small
//! v2 session) from the library; the other seeds are copies of `tests/fixtures`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::fmt::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use grasplab::data::{DeviceProfile, Session};
use grasplab::formats::csv_import::{read_csv, CsvMapping};
use grasplab::formats::eaf::read_eaf_bytes;
use grasplab::formats::htk_label::{read_lab_segments_str, read_lab_str, read_mlf_str};
use grasplab::formats::htk_param::read_param_bytes;
use grasplab::formats::mmf::read_mmf_str;
use grasplab::formats::slf::read_slf_str;
use grasplab::formats::textgrid::read_textgrid_bytes;
use grasplab::formats::xdf::read_xdf_bytes;
use grasplab::formats::FrameClock;
use grasplab::model::{ClassInventory, Grammar};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------
// A counting allocator: bytes live and the peak, per thread, so that a reader
// running on this thread is measured alone even while other tests run.

struct Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn note_alloc(n: usize) {
    // try_with: the thread-locals may be gone while a thread shuts down.
    let _ = LIVE.try_with(|l| {
        let v = l.get() + n as isize;
        l.set(v);
        let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
    });
}

fn note_free(n: usize) {
    let _ = LIVE.try_with(|l| l.set(l.get() - n as isize));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_alloc(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note_free(layout.size());
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_alloc(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_free(layout.size());
        note_alloc(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Runs `f` and returns the most bytes it had allocated at once (above what
/// was live when it started).
fn peak_of(f: impl FnOnce()) -> usize {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    f();
    (PEAK.with(Cell::get) - base).max(0) as usize
}

/// A reader may allocate this many times its input...
const ALLOC_FACTOR: usize = 64;
/// ...plus this much (tables, the profile, the class inventory, error text).
const ALLOC_SLACK: usize = 8 << 20;

// ---------------------------------------------------------------------------
// The readers.

/// The name every input is given; errors must contain it.
const NAME: &str = "fuzz-input";

/// What one run of a reader gave.
enum Run {
    Ok,
    /// The error's text.
    Err(String),
}

/// One reader under test: its corpus folder and how to run it on bytes.
struct Reader {
    name: &'static str,
    corpus: &'static str,
    run: Box<dyn Fn(&[u8]) -> Run>,
    /// The text errors must contain (the input's name or its path).
    names: String,
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus")
}

fn res<T, E: std::fmt::Display>(r: Result<T, E>) -> Run {
    match r {
        Ok(_) => Run::Ok,
        Err(e) => Run::Err(e.to_string()),
    }
}

fn text(b: &[u8]) -> std::borrow::Cow<'_, str> {
    String::from_utf8_lossy(b)
}

const MODELS: [&str; 17] = [
    "PoS", "PoH", "PoI", "PoE", "PoD", "Lat", "Tpd", "TVI", "TVII", "PMF", "CMF", "Tip", "PE", "Add", "RLS", "GARBAGE",
    "SIL",
];

/// A session folder in a temporary directory whose `session.json` or first
/// demonstration file is replaced by each input.
struct SessionRig {
    dir: tempfile::TempDir,
    target: PathBuf,
}

impl SessionRig {
    /// Copies the seed session `seed` and aims at its index (`demo == false`)
    /// or at its demonstration `u1_d000` (`demo == true`).
    fn new(seed: &Path, demo: bool) -> Self {
        let dir = tempfile::tempdir().expect("temp dir");
        std::fs::create_dir_all(dir.path().join("demos")).expect("demos dir");
        std::fs::copy(seed.join("session.json"), dir.path().join("session.json")).expect("copy index");
        for e in std::fs::read_dir(seed.join("demos")).expect("seed demos") {
            let e = e.expect("entry");
            std::fs::copy(e.path(), dir.path().join("demos").join(e.file_name())).expect("copy demo");
        }
        let target = if demo { dir.path().join("demos/u1_d000.json") } else { dir.path().join("session.json") };
        Self { dir, target }
    }

    fn run(&self, bytes: &[u8]) -> Run {
        if std::fs::write(&self.target, bytes).is_err() {
            return Run::Ok;
        }
        res(Session::load(self.dir.path()))
    }
}

fn readers() -> Vec<Reader> {
    let clock = FrameClock::from_period(0.01).expect("clock");
    let clock2 = clock.clone();
    let profile = DeviceProfile::cyberglove18_tactile16();
    let profile2 = profile.clone();
    let mapping_path = corpus_dir().join("csv_mapping/header.json");
    let mapping_text = std::fs::read_to_string(&mapping_path).expect("csv_mapping/header.json");
    let mapping = CsvMapping::from_json_str("header.json", &mapping_text).expect("seed mapping");
    let inventory = ClassInventory::kamakura();
    let v2 = corpus_dir().join("session/v2");
    let session_rig = SessionRig::new(&v2, false);
    let demo_rig = SessionRig::new(&v2, true);
    let session_names = session_rig.dir.path().display().to_string();
    let demo_names = demo_rig.dir.path().display().to_string();
    vec![
        Reader {
            name: "HTK parameter file",
            corpus: "htk_param",
            run: Box::new(|b| res(read_param_bytes(NAME, b))),
            names: NAME.into(),
        },
        Reader {
            name: "HTK label file",
            corpus: "htk_label",
            // Timed files also go through the conversion to frame segments.
            run: Box::new(|b| match read_lab_str(NAME, &text(b)) {
                Ok(l) if l.iter().all(|l| l.start.is_some() && l.end.is_some()) => {
                    res(read_lab_segments_str(NAME, &text(b), 100_000))
                }
                Ok(_) => Run::Ok,
                Err(e) => Run::Err(e.to_string()),
            }),
            names: NAME.into(),
        },
        Reader { name: "MLF", corpus: "mlf", run: Box::new(|b| res(read_mlf_str(NAME, &text(b)))), names: NAME.into() },
        Reader {
            name: "MMF",
            corpus: "mmf",
            run: Box::new(move |b| res(read_mmf_str(NAME, &text(b), &inventory))),
            names: NAME.into(),
        },
        Reader {
            name: "ELAN EAF",
            corpus: "eaf",
            run: Box::new(move |b| res(read_eaf_bytes(NAME, b, &clock))),
            names: NAME.into(),
        },
        Reader {
            name: "Praat TextGrid",
            corpus: "textgrid",
            run: Box::new(move |b| res(read_textgrid_bytes(NAME, b, &clock2))),
            names: NAME.into(),
        },
        Reader {
            name: "CSV recording",
            corpus: "csv_data",
            run: Box::new(move |b| res(read_csv(NAME, b, &mapping, &profile))),
            names: NAME.into(),
        },
        Reader {
            name: "CSV mapping",
            corpus: "csv_mapping",
            run: Box::new(move |b| match CsvMapping::from_json_str(NAME, &text(b)) {
                Ok(m) => res(m.check(&profile2)),
                Err(e) => Run::Err(e.to_string()),
            }),
            names: NAME.into(),
        },
        Reader {
            name: "device profile",
            corpus: "profile",
            run: Box::new(|b| res(DeviceProfile::from_json_str(&text(b), Path::new(NAME)))),
            names: NAME.into(),
        },
        Reader {
            name: "grammar",
            corpus: "grammar",
            run: Box::new(|b| res(Grammar::parse(&text(b), &MODELS))),
            // Grammar errors carry the line and column; the caller adds the file.
            names: "line ".into(),
        },
        Reader {
            name: "SLF word network",
            corpus: "slf",
            run: Box::new(|b| res(read_slf_str(NAME, &text(b)))),
            names: NAME.into(),
        },
        Reader { name: "XDF", corpus: "xdf", run: Box::new(|b| res(read_xdf_bytes(b, NAME))), names: NAME.into() },
        Reader {
            name: "session index (session.json)",
            corpus: "session_index",
            run: Box::new(move |b| session_rig.run(b)),
            names: session_names,
        },
        Reader {
            name: "demonstration JSON",
            corpus: "demo",
            run: Box::new(move |b| demo_rig.run(b)),
            names: demo_names,
        },
    ]
}

// ---------------------------------------------------------------------------
// Mutations.

/// Integers that break size arithmetic, as big-endian 4- and 2-byte words.
const HOSTILE_INTS: [u32; 8] = [0x7fff_ffff, 0x8000_0000, 0xffff_ffff, 0, 1, 0x0001_0000, 0x7fff, 0xffff];

/// Tokens that break text parsers.
const HOSTILE_TOKENS: [&str; 24] = [
    "2147483647",
    "4294967296",
    "18446744073709551616",
    "1000000000",
    "-1",
    "0",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e309",
    "-0",
    "\"",
    "\\",
    "\n",
    "\u{0}",
    "\u{feff}",
    "é",
    "[[[[[[[[[[[[[[[[",
    "((((((((((((((((",
    "{\"a\":",
    "<NumStates> 1000000000",
    "<TransP> 65536",
    "size = 2147483647",
];

fn mutate(rng: &mut ChaCha8Rng, seeds: &[Vec<u8>]) -> (Vec<u8>, &'static str) {
    let mut out = seeds[rng.random_range(0..seeds.len())].clone();
    // One to three mutations stacked: single ones rarely reach deep code.
    let n = rng.random_range(1..=3);
    let mut kinds = Vec::new();
    for _ in 0..n {
        let kind = rng.random_range(0..6);
        kinds.push(kind);
        let len = out.len();
        match kind {
            // Truncate.
            0 => {
                let cut = if len == 0 { 0 } else { rng.random_range(0..len) };
                out.truncate(cut);
            }
            // Flip one to eight bits.
            1 if len > 0 => {
                for _ in 0..rng.random_range(1..=8) {
                    let i = rng.random_range(0..len);
                    out[i] ^= 1 << rng.random_range(0..8);
                }
            }
            // Splice: a prefix of this input and a suffix of another seed.
            2 => {
                let other = &seeds[rng.random_range(0..seeds.len())];
                let a = if len == 0 { 0 } else { rng.random_range(0..=len) };
                let b = if other.is_empty() { 0 } else { rng.random_range(0..=other.len()) };
                out.truncate(a);
                out.extend_from_slice(&other[b..]);
            }
            // Repeat a chunk up to 1000 times (deep nesting, long lists).
            3 if len > 0 => {
                let s = rng.random_range(0..len);
                let e = (s + rng.random_range(1..=32)).min(len);
                let chunk = out[s..e].to_vec();
                let times = *[2usize, 10, 100, 1000].get(rng.random_range(0..4)).unwrap_or(&2);
                let mut rep = Vec::with_capacity(chunk.len() * times);
                for _ in 0..times {
                    rep.extend_from_slice(&chunk);
                }
                out.splice(e..e, rep);
            }
            // Overwrite with a hostile integer (header fields of binary files).
            4 if len >= 2 => {
                let v = HOSTILE_INTS[rng.random_range(0..HOSTILE_INTS.len())];
                if len >= 4 && rng.random_bool(0.5) {
                    // Aligned, where binary headers keep their fields.
                    let i = rng.random_range(0..=(len - 4)) & !1;
                    out[i..i + 4].copy_from_slice(&v.to_be_bytes());
                } else {
                    let i = rng.random_range(0..=(len - 2));
                    out[i..i + 2].copy_from_slice(&(v as u16).to_be_bytes());
                }
            }
            // Insert or substitute a hostile token, often in place of a number.
            _ => {
                let tok = HOSTILE_TOKENS[rng.random_range(0..HOSTILE_TOKENS.len())].as_bytes();
                let at = if len == 0 { 0 } else { rng.random_range(0..=len) };
                // Replace the number that starts here, if one does.
                let mut end = at;
                while end < len && (out[end].is_ascii_digit() || out[end] == b'.' || out[end] == b'-') {
                    end += 1;
                }
                out.splice(at..end, tok.iter().copied());
            }
        }
    }
    let name = match kinds.first() {
        Some(0) => "truncate",
        Some(1) => "bit flip",
        Some(2) => "splice",
        Some(3) => "repeat",
        Some(4) => "hostile int",
        _ => "hostile token",
    };
    (out, name)
}

// ---------------------------------------------------------------------------
// The harness.

#[derive(Default)]
struct Counts {
    tried: u64,
    ok: u64,
    err: u64,
    panics: u64,
    /// Errors whose text does not name the input.
    unnamed: u64,
    /// Inputs over the allocation bound.
    over_alloc: u64,
    max_alloc_ratio: f64,
    first_problem: Option<String>,
}

fn load_seeds(dir: &Path) -> Vec<Vec<u8>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files.iter().map(|p| std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).collect()
}

fn crash_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz_crashes")
}

fn run_one(r: &Reader, input: &[u8], how: &str, c: &mut Counts) {
    c.tried += 1;
    let mut outcome = None;
    let peak = peak_of(|| {
        outcome = Some(catch_unwind(AssertUnwindSafe(|| (r.run)(input))));
    });
    let problem = match outcome {
        Some(Ok(Run::Ok)) => {
            c.ok += 1;
            None
        }
        Some(Ok(Run::Err(msg))) => {
            c.err += 1;
            if how == "seed" {
                Some(format!("seed refused: {msg}"))
            } else if msg.contains(&r.names) {
                None
            } else {
                c.unnamed += 1;
                Some(format!("error does not name the input: {msg}"))
            }
        }
        _ => {
            c.panics += 1;
            Some("panicked".to_string())
        }
    };
    let bound = ALLOC_FACTOR * input.len() + ALLOC_SLACK;
    c.max_alloc_ratio = c.max_alloc_ratio.max(peak as f64 / (input.len().max(1)) as f64);
    let problem = problem.or_else(|| {
        (peak > bound).then(|| {
            c.over_alloc += 1;
            format!("allocated {peak} bytes for a {}-byte input (bound {bound})", input.len())
        })
    });
    if let Some(p) = problem {
        let dir = crash_dir();
        let _ = std::fs::create_dir_all(&dir);
        let file = dir.join(format!("{}-{}.bin", r.corpus, c.tried));
        let _ = std::fs::write(&file, input);
        if c.first_problem.is_none() {
            c.first_problem = Some(format!("{p} ({how}; input saved as {})", file.display()));
        }
    }
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

#[test]
fn every_reader_survives_mutated_inputs() {
    let total = Duration::from_secs_f64(env_or("GRASPLAB_FUZZ_SECS", 60.0));
    let seed: u64 = env_or("GRASPLAB_FUZZ_SEED", 1);
    // Keep panics quiet: they are counted, and the input is saved.
    std::panic::set_hook(Box::new(|_| {}));
    let readers = readers();
    let share = total / readers.len() as u32;
    let mut summary = String::new();
    let _ = writeln!(
        summary,
        "fuzz_readers: {:.0} s budget ({:.1} s per reader), seed {seed}",
        total.as_secs_f64(),
        share.as_secs_f64()
    );
    let _ = writeln!(
        summary,
        "| reader | seeds | inputs tried | accepted | refused with an error | panics | errors not naming the file | over the allocation bound | peak allocation / input size (max) |"
    );
    let _ = writeln!(summary, "|---|---|---|---|---|---|---|---|---|");
    let mut failures = Vec::new();
    for (k, r) in readers.iter().enumerate() {
        let seeds = load_seeds(&corpus_dir().join(r.corpus));
        assert!(!seeds.is_empty(), "no seeds in tests/fuzz_corpus/{}", r.corpus);
        let mut c = Counts::default();
        // The seeds themselves must load: a corpus of broken files tests little.
        for s in &seeds {
            run_one(r, s, "seed", &mut c);
        }
        if c.err + c.panics > 0 {
            let _ = std::panic::take_hook();
            panic!("{}: a seed in tests/fuzz_corpus/{} does not load: {:?}", r.name, r.corpus, c.first_problem);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(1000).wrapping_add(k as u64));
        let start = Instant::now();
        while start.elapsed() < share {
            // Batches of 16 between clock reads.
            for _ in 0..16 {
                let (input, how) = mutate(&mut rng, &seeds);
                run_one(r, &input, how, &mut c);
            }
        }
        let _ = writeln!(
            summary,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |",
            r.name,
            seeds.len(),
            c.tried,
            c.ok,
            c.err,
            c.panics,
            c.unnamed,
            c.over_alloc,
            c.max_alloc_ratio
        );
        if let Some(p) = &c.first_problem {
            failures.push(format!("{}: {p}", r.name));
        }
    }
    let _ = std::panic::take_hook();
    eprint!("{summary}");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz_readers_summary.txt");
    let _ = std::fs::write(&out, &summary);
    eprintln!("summary written to {}", out.display());
    assert!(failures.is_empty(), "problems found:\n{}", failures.join("\n"));
}

// ---------------------------------------------------------------------------
// Hostile headers, one by one: each must be refused quickly and cheaply.

#[test]
fn hostile_sizes_are_refused_without_allocating() {
    let mut cases: Vec<(&str, Box<dyn Fn() -> bool>)> = Vec::new();
    // An HTK file that claims 2^31 - 1 samples of 4 bytes and holds one.
    let mut htk = Vec::new();
    htk.extend_from_slice(&0x7fff_ffffi32.to_be_bytes());
    htk.extend_from_slice(&100_000i32.to_be_bytes());
    htk.extend_from_slice(&4i16.to_be_bytes());
    htk.extend_from_slice(&9i16.to_be_bytes());
    htk.extend_from_slice(&1.0f32.to_be_bytes());
    cases.push(("HTK 2^31 samples", Box::new(move || read_param_bytes(NAME, &htk).is_err())));
    // A Gaussian that announces a billion numbers, and a 2^32-wide TransP.
    let inv = ClassInventory::kamakura();
    let mmf = "~h \"A\" <BeginHMM> <NumStates> 3 <State> 2 <Mean> 1000000000 0.0";
    let inv2 = inv.clone();
    cases.push(("MMF <Mean> 1e9", Box::new(move || read_mmf_str(NAME, mmf, &inv).is_err())));
    let tp = "~t \"T\" <TransP> 4294967296 0.0";
    cases.push(("MMF <TransP> 2^32", Box::new(move || read_mmf_str(NAME, tp, &inv2).is_err())));
    // A TextGrid promising 2^31 intervals.
    let tg = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\nxmin = 0\nxmax = 1\ntiers? <exists>\nsize = 1\nitem []:\nitem [1]:\nclass = \"IntervalTier\"\nname = \"r\"\nxmin = 0\nxmax = 1\nintervals: size = 2147483647\n";
    let clock = FrameClock::from_period(0.01).expect("clock");
    cases.push(("TextGrid size 2^31", Box::new(move || read_textgrid_bytes(NAME, tg.as_bytes(), &clock).is_err())));
    // A grammar nested 100,000 brackets deep (the parser must not overflow the
    // stack) and definitions that double 40 times (2^40 models once expanded).
    let deep = format!("{}PoS{}", "(".repeat(100_000), ")".repeat(100_000));
    cases.push(("grammar nested 1e5 deep", Box::new(move || Grammar::parse(&deep, &MODELS).is_err())));
    let mut doubling = String::from("A0 = PoS RLS\n");
    for i in 1..=40 {
        let _ = writeln!(doubling, "A{i} = A{} A{}", i - 1, i - 1);
    }
    doubling.push_str("A40\n");
    cases.push(("grammar 2^40 expansion", Box::new(move || Grammar::parse(&doubling, &MODELS).is_err())));
    let stars = format!("PoS{} RLS", "*".repeat(100_000));
    cases.push(("grammar 1e5 postfix operators", Box::new(move || Grammar::parse(&stars, &MODELS).is_ok())));
    // A profile JSON nested deeply (serde_json's recursion limit must hold).
    let nested = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    cases.push((
        "JSON nested 1e5 deep",
        Box::new(move || DeviceProfile::from_json_str(&nested, Path::new(NAME)).is_err()),
    ));
    for (what, f) in cases {
        let start = Instant::now();
        let mut refused = false;
        let peak = peak_of(|| refused = f());
        assert!(refused, "{what}: not refused");
        assert!(peak < 64 << 20, "{what}: allocated {peak} bytes");
        assert!(start.elapsed() < Duration::from_secs(5), "{what}: took {:?}", start.elapsed());
    }
}

// ---------------------------------------------------------------------------
// The generated part of the corpus.

#[test]
#[ignore = "rewrites tests/fuzz_corpus from the library; run by hand"]
fn regenerate_corpus() {
    use grasplab::data::{Demonstration, RawFrames, UserRecord};
    use grasplab::formats::htk_param::{write_param_bytes, BaseKind, HtkParams, ParmKind, QUAL_C};
    use grasplab::model::{ObsMatrix, Segment};
    let root = corpus_dir();
    let obs = ObsMatrix::from_flat(3, (0..30).map(|i| (i as f64 * 0.37).sin() * 10.0).collect()).expect("obs");
    let dir = root.join("htk_param");
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(dir.join("user.htk"), write_param_bytes(&HtkParams::user(obs.clone(), 100_000)).expect("user"))
        .expect("write");
    let c = HtkParams { kind: ParmKind::new(BaseKind::User, QUAL_C), period: 100_000, obs };
    std::fs::write(dir.join("compressed.htk"), write_param_bytes(&c).expect("compressed")).expect("write");
    // A small v2 session: the first 30 frames of two sample demonstrations.
    let sample = Session::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/sample")).expect("sample");
    let mut s = Session::new("fuzz seed", sample.profile.clone());
    s.users.push(UserRecord {
        id: "User1".into(),
        description: "seed".into(),
        calibration: None,
        calibration_poses: None,
        hand_scale: None,
    });
    for (k, d) in sample.demonstrations.iter().take(2).enumerate() {
        let nc = d.raw.channels;
        let demo = Demonstration {
            id: format!("u1_d00{k}"),
            user: "User1".into(),
            timestamps: d.timestamps[..30].to_vec(),
            raw: RawFrames::new(nc, d.raw.data[..30 * nc].to_vec()).expect("frames"),
            profile: d.profile.clone(),
            transcription: vec!["PoS".into(), "RLS".into()],
            reference: Some(vec![Segment::new("SIL", 0, 4), Segment::new("PoS", 5, 19), Segment::new("RLS", 20, 29)]),
            truth: None,
            hypothesis: None,
        };
        s.demonstrations.push(demo);
    }
    s.split.train.push("u1_d000".into());
    s.split.test.push("u1_d001".into());
    s.mask = sample.mask.clone();
    let v2 = root.join("session/v2");
    let _ = std::fs::remove_dir_all(&v2);
    s.save_json(&v2).expect("save");
    for (from, to) in [("session/v2/session.json", "session_index/v2.json")] {
        std::fs::create_dir_all(root.join(to).parent().expect("parent")).expect("dir");
        std::fs::copy(root.join(from), root.join(to)).expect("copy");
    }
    std::fs::create_dir_all(root.join("demo")).expect("dir");
    std::fs::copy(root.join("session/v2/demos/u1_d000.json"), root.join("demo/u1_d000.json")).expect("copy");
}
