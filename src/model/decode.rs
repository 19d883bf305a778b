//! Token-passing Viterbi decoding over a grammar network, batch or streaming,
//! and forced alignment of a transcription (like HTK's HVite and HVite -a).
//!
//! Every emitting state of every model instance holds one token: the best
//! log score of a path ending there and the word-end record of the path's
//! history. When a token leaves an instance it becomes a record (label, end
//! frame, score, previous record); the records of the best final token give
//! the segments.
//!
//! Streaming: after each frame the decoder finds the most recent record that
//! every live token descends from. Everything up to it can no longer change, so
//! its segments are emitted at once (partial traceback). On the same frames the
//! emitted segments plus the final traceback equal batch decoding exactly,
//! because batch decoding is the same code run to the end. An optional latency
//! bound forces a decision when no common ancestor appears for too long (then
//! the output may differ from batch decoding; this is off by default).

use super::align::viterbi_model;
use super::emission::EmissionTable;
use super::gaussian::{LSMALL, LZERO};
use super::hmm::ModelSet;
use super::logtrans::LogTrans;
use super::network::{Network, NetworkError};
use super::obs::ObsMatrix;
use super::segment::Segment;
use serde::{Deserialize, Serialize};
use thiserror::Error;

const NONE: u32 = u32::MAX;

/// Frames between two searches for a common ancestor. The search costs about
/// as much as a frame of token passing, so doing it every few frames keeps
/// decoding fast while adding at most this many frames (80 ms at 100 Hz) of
/// latency to streaming output.
const TRACEBACK_INTERVAL: usize = 8;

/// Decoding settings (HVite's `-p`, `-s`, `-t`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecodeConfig {
    /// Log score added at every model entry; negative values discourage
    /// insertions.
    pub insertion_penalty: f64,
    /// Factor applied to the grammar's link log weights.
    pub grammar_scale: f64,
    /// Prune tokens more than this below the frame's best (off when `None`).
    pub beam: Option<f64>,
    /// Streaming only: commit the best path's oldest undecided segment once
    /// it ended this many frames ago, although other paths still disagree
    /// (off when `None`).
    pub max_latency: Option<usize>,
    /// Streaming only: decide a segment once every path within this log
    /// score of the frame's best agrees on it, and drop the paths that do
    /// not (off when `None`: every surviving path must agree). Unlike a
    /// beam, nothing is pruned while paths are near: a model just entered,
    /// `|insertion penalty|` below the best, lives on.
    pub decision_margin: Option<f64>,
}

impl Default for DecodeConfig {
    fn default() -> Self {
        Self { insertion_penalty: 0.0, grammar_scale: 1.0, beam: None, max_latency: None, decision_margin: None }
    }
}

/// Decoding that cannot be done.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DecodeError {
    /// The network could not be built.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// No path through the network explains the frames (too few frames for
    /// the grammar, or everything pruned).
    #[error(
        "no path through the network explains the {0} frames (too short for the grammar, or the beam is too narrow)"
    )]
    NoPath(usize),
    /// Frames of the wrong dimension.
    #[error("frame {frame} has {got} features but the models have {want}")]
    Dimension {
        /// The frame.
        frame: usize,
        /// Its dimension.
        got: usize,
        /// The models' dimension.
        want: usize,
    },
    /// A NaN or infinite feature.
    #[error("feature {dim} of frame {frame} is not a finite number")]
    NonFinite {
        /// The frame.
        frame: usize,
        /// The feature.
        dim: usize,
    },
    /// The model set is unusable.
    #[error("invalid model set: {0}")]
    Models(String),
}

/// The result of decoding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decoded {
    /// The segments, in time order, covering every frame.
    pub segments: Vec<Segment>,
    /// The total score of the best path (acoustic, transitions, grammar
    /// weights and insertion penalties).
    pub score: f64,
}

#[derive(Clone, Copy)]
struct Record {
    inst: u32,
    end: u32,
    score: f64,
    prev: u32,
}

/// Where one model instance's data lie.
#[derive(Clone, Copy)]
struct InstanceLayout {
    /// Index into the decoder's transitions and the emission table's models.
    model: usize,
    /// Index of its first state's emission in the frame's emission vector.
    emit: usize,
    /// Index of its first token.
    tok: usize,
}

/// Token passing inside one instance for one frame: from the previous
/// frame's tokens `sc`/`rc` and the entry token, the new tokens `ns`/`nr`
/// (emission `b` included).
///
/// Candidates for each state are compared in a fixed order, the entry first,
/// then predecessors by increasing index, keeping the first of equal scores;
/// the specialised loops keep that order, so every path gives the same tokens
/// bit for bit. `generic` forces the predecessor-list loop (for tests).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pass_instance(
    tr: &LogTrans,
    b: &[f64],
    sc: &[f64],
    rc: &[u32],
    ns: &mut [f64],
    nr: &mut [u32],
    (en, enrec): (f64, u32),
    generic: bool,
) {
    let n = tr.n;
    let (b, sc, rc, ns, nr, entry) = (&b[..n], &sc[..n], &rc[..n], &mut ns[..n], &mut nr[..n], &tr.entry[..n]);
    let entry_live = en > LSMALL;
    match (&tr.chain, &tr.dense) {
        (Some(ch), _) if !generic => {
            // Chain (left-to-right) model: the candidates of state j are the
            // entry, token j-1 and token j. Absent links are −∞ and never win,
            // so no link needs a test. A live entry candidate always beats the
            // LZERO start (it is the sum of two values above LSMALL = LZERO/2),
            // as in the general loop, where it replaces the start outright.
            let (ent, adv, stay) = (&ch.entry[..n], &ch.advance[..n], &ch.stay[..n]);
            let en = if entry_live { en } else { f64::NEG_INFINITY };
            // One state: the three candidates in order, the first of equals kept.
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn state(
                (en, enrec): (f64, u32),
                ent: f64,
                (ps, pr): (f64, u32),
                adv: f64,
                (ss, sr): (f64, u32),
                stay: f64,
                b: f64,
            ) -> (f64, u32) {
                let (mut s, mut r) = (LZERO, NONE);
                let c = en + ent;
                if c > s {
                    (s, r) = (c, enrec);
                }
                let c = ps + adv;
                if c > s {
                    (s, r) = (c, pr);
                }
                let c = ss + stay;
                if c > s {
                    (s, r) = (c, sr);
                }
                (if s > LSMALL { s + b } else { LZERO }, r)
            }
            if n > 0 {
                let (s, r) =
                    state((en, enrec), ent[0], (f64::NEG_INFINITY, NONE), adv[0], (sc[0], rc[0]), stay[0], b[0]);
                (ns[0], nr[0]) = (s, r);
            }
            // States 1.. have a predecessor j-1: a branch-free loop with no
            // reduction, which the compiler vectorises.
            for j in 1..n {
                let (s, r) = state((en, enrec), ent[j], (sc[j - 1], rc[j - 1]), adv[j], (sc[j], rc[j]), stay[j], b[j]);
                (ns[j], nr[j]) = (s, r);
            }
        }
        (_, Some(dense)) if !generic => {
            // Row at a time: every lane j is independent, so this vectorises.
            for j in 0..n {
                let from_entry = entry_live && entry[j] > LSMALL;
                ns[j] = if from_entry { en + entry[j] } else { LZERO };
                nr[j] = if from_entry { enrec } else { NONE };
            }
            for ((&si, &ri), row) in sc.iter().zip(rc).zip(dense.chunks_exact(n)) {
                if si <= LSMALL {
                    continue;
                }
                for ((s, r), la) in ns.iter_mut().zip(nr.iter_mut()).zip(row) {
                    let c = si + la;
                    let better = c > *s;
                    *r = if better { ri } else { *r };
                    *s = if better { c } else { *s };
                }
            }
            for (s, bj) in ns.iter_mut().zip(b) {
                *s = if *s > LSMALL { *s + bj } else { LZERO };
            }
        }
        _ => {
            for j in 0..n {
                let (mut s, mut r) =
                    if entry_live && entry[j] > LSMALL { (en + entry[j], enrec) } else { (LZERO, NONE) };
                for &(i, la) in tr.preds(j) {
                    // SAFETY: LogTrans only lists predecessors i < n.
                    let (c, ri) = unsafe { (*sc.get_unchecked(i) + la, *rc.get_unchecked(i)) };
                    if c > s {
                        s = c;
                        r = ri;
                    }
                }
                let s = if s > LSMALL { s + b[j] } else { LZERO };
                ns[j] = s;
                nr[j] = r;
            }
        }
    }
}

/// The record of instance `u` ending at frame `t` (with exit token
/// `exits[u]`), created once per frame: `made` remembers it.
fn record_for(records: &mut Vec<Record>, u: usize, t: u32, exits: &[(f64, u32)], made: &mut [u32]) -> u32 {
    if made[u] == NONE {
        records.push(Record { inst: u as u32, end: t, score: exits[u].0, prev: exits[u].1 });
        made[u] = (records.len() - 1) as u32;
    }
    made[u]
}

/// A streaming Viterbi decoder. Feed frames with [`Decoder::push`], collect
/// certain segments with [`Decoder::take_ready`], end with [`Decoder::finish`].
pub struct Decoder<'a> {
    set: &'a ModelSet,
    net: &'a Network,
    cfg: DecodeConfig,
    table: EmissionTable,
    /// Per instance: where its transitions, emissions and tokens are.
    inst: Vec<InstanceLayout>,
    trans: Vec<LogTrans>,
    /// Whether any instance is a tee model (else entry propagation takes one
    /// round).
    any_tee: bool,
    /// Per instance: its incoming links (source instance, scaled grammar log
    /// weight), by source then by the source's successor order.
    incoming: Vec<Vec<(usize, f64)>>,
    /// Per instance: the first instance with the same incoming links (in the
    /// thesis grammar all grasp models share theirs), whose best entry it
    /// shares.
    incoming_group: Vec<usize>,
    /// Use only the general token-passing loop (sparse predecessor lists),
    /// to check the specialised ones against it.
    generic: bool,
    score: Vec<f64>,
    rec: Vec<u32>,
    next_score: Vec<f64>,
    next_rec: Vec<u32>,
    /// Entry tokens for the coming frame, per instance.
    entry: Vec<(f64, u32)>,
    /// Exit of each instance at the last frame.
    exit: Vec<(f64, u32)>,
    records: Vec<Record>,
    b: Vec<f64>,
    comp: Vec<f64>,
    frames: usize,
    /// The last record emitted and frames it covers.
    committed: u32,
    committed_end: usize,
    ready: Vec<Segment>,
    live_after_gc: usize,
    /// Whether a latency bound or a decision margin decided before every
    /// path agreed (the path may then be unable to complete the grammar).
    forced: bool,
    /// Scratch buffers reused every frame.
    buf_entry: Vec<(f64, usize)>,
    buf_made: Vec<u32>,
    buf_exits: Vec<(f64, u32)>,
    /// Whether segment scores include their entry (see
    /// [`Decoder::scores_include_entry`]).
    entry_in_scores: bool,
}

impl<'a> Decoder<'a> {
    /// Chooses what a segment's score holds. By default (false) it is the
    /// segment's model score alone: the log-likelihood of its frames and the
    /// transitions inside the model. With `true` it also holds the segment's
    /// entry, the insertion penalty and the scaled grammar weight of the link
    /// into it: HVite's label scores (HRec's `LArcTotLike`: acoustic +
    /// language-model x scale + word penalty); the segments' scores then add
    /// up to the path's total less the scaled weight into the network end.
    pub fn scores_include_entry(&mut self, yes: bool) {
        self.entry_in_scores = yes;
    }

    /// A decoder for `net` (compiled against `set`).
    pub fn new(set: &'a ModelSet, net: &'a Network, cfg: DecodeConfig) -> Result<Self, DecodeError> {
        set.validate().map_err(DecodeError::Models)?;
        let mut used: Vec<usize> = net.instances.iter().map(|i| i.model).collect();
        used.sort_unstable();
        used.dedup();
        let table = EmissionTable::new(set, &used);
        let trans: Vec<LogTrans> = used.iter().map(|&m| LogTrans::new(set, m)).collect();
        let inst_model: Vec<usize> = net.instances.iter().map(|i| used.binary_search(&i.model).unwrap_or(0)).collect();
        let mut inst = Vec::with_capacity(inst_model.len());
        let mut n = 0;
        for &u in &inst_model {
            inst.push(InstanceLayout { model: u, emit: table.offset(u), tok: n });
            n += trans[u].n;
        }
        let any_tee = inst_model.iter().any(|&u| trans[u].tee > LSMALL);
        let mut incoming = vec![Vec::new(); net.instances.len()];
        for (u, succ) in net.successors.iter().enumerate() {
            for &(v, w) in succ {
                if let Some(inc) = incoming.get_mut(v) {
                    inc.push((u, cfg.grammar_scale * w));
                }
            }
        }
        let entry = net
            .start
            .iter()
            .map(|&w| if w > LSMALL { (cfg.grammar_scale * w + cfg.insertion_penalty, NONE) } else { (LZERO, NONE) })
            .collect();
        let ni = net.instances.len();
        Ok(Self {
            set,
            net,
            table: table.clone(),
            inst,
            trans,
            any_tee,
            incoming_group: (0..incoming.len())
                .map(|v| (0..v).find(|&g| incoming[g] == incoming[v]).unwrap_or(v))
                .collect(),
            incoming,
            generic: false,
            score: vec![LZERO; n],
            rec: vec![NONE; n],
            next_score: vec![LZERO; n],
            next_rec: vec![NONE; n],
            entry,
            exit: vec![(LZERO, NONE); ni],
            records: Vec::new(),
            b: vec![0.0; table.num_states()],
            comp: vec![0.0; table.num_components()],
            frames: 0,
            committed: NONE,
            committed_end: 0,
            ready: Vec::new(),
            live_after_gc: 0,
            forced: false,
            buf_entry: Vec::with_capacity(ni),
            buf_made: Vec::with_capacity(ni),
            buf_exits: Vec::with_capacity(ni),
            entry_in_scores: false,
            cfg,
        })
    }

    /// Frames consumed so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Word-end records held in memory (for memory measurements).
    pub fn records_held(&self) -> usize {
        self.records.len()
    }

    /// Bytes of decoder state (tokens, records, tables), for memory reports.
    pub fn memory_bytes(&self) -> usize {
        self.records.capacity() * std::mem::size_of::<Record>()
            + (self.score.len() * 2) * (8 + 4)
            + (self.b.len() + self.comp.len()) * 8
            + self.table.num_components() * self.set.dim() * 16
    }

    /// Consumes one frame.
    pub fn push(&mut self, x: &[f64]) -> Result<(), DecodeError> {
        let want = self.set.dim();
        if x.len() != want {
            return Err(DecodeError::Dimension { frame: self.frames, got: x.len(), want });
        }
        if let Some(d) = x.iter().position(|v| !v.is_finite()) {
            return Err(DecodeError::NonFinite { frame: self.frames, dim: d });
        }
        self.table.compute(x, &mut self.comp, &mut self.b);
        self.step()
    }

    /// Consumes one frame of missing time (a driver's pause): no observation,
    /// so every state's output log-probability is 0 and only the transitions
    /// (the models' durations) and the grammar decide where the path goes.
    pub fn push_missing(&mut self) -> Result<(), DecodeError> {
        self.b.fill(0.0);
        self.step()
    }

    /// Token passing for one frame whose output probabilities are in `b`.
    fn step(&mut self) -> Result<(), DecodeError> {
        let t = self.frames as u32;
        let best = self.pass_all();
        std::mem::swap(&mut self.score, &mut self.next_score);
        std::mem::swap(&mut self.rec, &mut self.next_rec);
        if best <= LSMALL {
            self.frames += 1;
            return Err(DecodeError::NoPath(self.frames));
        }
        if let Some(beam) = self.cfg.beam {
            let thr = best - beam;
            for s in &mut self.score {
                if *s < thr {
                    *s = LZERO;
                }
            }
        }
        // Exits, from the states that have an exit transition (in increasing
        // order, so ties go to the lowest state as in a full scan).
        for (inst, ex) in self.inst.iter().zip(self.exit.iter_mut()) {
            let (sc, rc) = (&self.score[inst.tok..], &self.rec[inst.tok..]);
            let mut best = (LZERO, NONE);
            for &(i, la) in &self.trans[inst.model].exits {
                let (s, r) = (sc[i], rc[i]);
                let c = s + la;
                // Non-short-circuit `&`: selects instead of hard-to-predict branches.
                let take = (s > LSMALL) & (c > best.0);
                best = (if take { c } else { best.0 }, if take { r } else { best.1 });
            }
            *ex = best;
        }
        self.propagate(t);
        self.frames += 1;
        if self.frames % TRACEBACK_INTERVAL == 0 {
            self.partial_traceback();
        }
        Ok(())
    }

    /// Token passing through every instance for one frame, into
    /// `next_score`/`next_rec`; returns the best new score. Compiled for AVX2
    /// too when the CPU has it (wider vectors for the chain and dense loops;
    /// the same operations in the same order, so the same results).
    fn pass_all(&mut self) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports the feature the function is compiled for.
                return unsafe { self.pass_all_avx2() };
            }
        }
        self.pass_all_portable()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn pass_all_avx2(&mut self) -> f64 {
        self.pass_all_portable()
    }

    #[inline(always)]
    fn pass_all_portable(&mut self) -> f64 {
        for (inst, &entry) in self.inst.iter().zip(&self.entry) {
            let tr = &self.trans[inst.model];
            let (off, n) = (inst.tok, tr.n);
            pass_instance(
                tr,
                &self.b[inst.emit..inst.emit + n],
                &self.score[off..off + n],
                &self.rec[off..off + n],
                &mut self.next_score[off..off + n],
                &mut self.next_rec[off..off + n],
                entry,
                self.generic,
            );
        }
        // The best new score, over four lanes so that the comparisons do not
        // form one long chain (the maximum does not depend on the order).
        let mut lanes = [LZERO; 4];
        let mut chunks = self.next_score.chunks_exact(4);
        for c in &mut chunks {
            for (l, &s) in lanes.iter_mut().zip(c) {
                if s > *l {
                    *l = s;
                }
            }
        }
        let mut best = LZERO;
        for &s in lanes.iter().chain(chunks.remainder()) {
            if s > best {
                best = s;
            }
        }
        best
    }

    /// Computes the entry tokens for the next frame from this frame's exits,
    /// passing through tee models (which consume no frame).
    fn propagate(&mut self, t: u32) {
        if !self.any_tee {
            self.propagate_no_tee(t);
            return;
        }
        let ni = self.net.instances.len();
        let mut entry = std::mem::take(&mut self.buf_entry);
        entry.clear();
        entry.resize(ni, (LZERO, usize::MAX));
        let mut exit_rec = std::mem::take(&mut self.buf_made);
        exit_rec.clear();
        exit_rec.resize(ni, NONE);
        let mut exits = std::mem::take(&mut self.buf_exits);
        exits.clear();
        exits.extend_from_slice(&self.exit);
        // Tee chains may need several rounds; the network is finite, so at most
        // one round per instance.
        for _round in 0..ni.max(1) {
            for u in 0..ni {
                let (xs, _) = exits[u];
                if xs <= LSMALL {
                    continue;
                }
                for &(v, w) in &self.net.successors[u] {
                    let c = xs + self.cfg.grammar_scale * w + self.cfg.insertion_penalty;
                    if c > entry[v].0 {
                        entry[v] = (c, u);
                    }
                }
            }
            if !self.any_tee {
                break;
            }
            // Tee instances exit straight from their entry.
            let mut changed = false;
            for v in 0..ni {
                let tee = self.trans[self.inst[v].model].tee;
                if tee > LSMALL && entry[v].0 > LSMALL && entry[v].0 + tee > exits[v].0 + 1e-12 {
                    // The tee passage is a zero-length segment; record its source.
                    let src = entry[v].1;
                    let r = self.record_for(src, t, &exits, &mut exit_rec);
                    exits[v] = (entry[v].0 + tee, r);
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        for v in 0..ni {
            let (s, src) = entry[v];
            self.entry[v] =
                if s > LSMALL { (s, self.record_for(src, t, &exits, &mut exit_rec)) } else { (LZERO, NONE) };
        }
        std::mem::swap(&mut self.exit, &mut exits);
        self.buf_entry = entry;
        self.buf_made = exit_rec;
        self.buf_exits = exits;
    }

    /// [`Self::propagate`] for networks without tee models: each entry is the
    /// best of its incoming links, visited in the order the general version
    /// meets them (by source instance, then link), keeping the first of equal
    /// scores, and records are made in the same order, so the outcome is the
    /// same.
    fn propagate_no_tee(&mut self, t: u32) {
        let mut made = std::mem::take(&mut self.buf_made);
        made.clear();
        made.resize(self.exit.len(), NONE);
        let pen = self.cfg.insertion_penalty;
        let mut group_best = std::mem::take(&mut self.buf_entry);
        group_best.clear();
        group_best.resize(self.exit.len(), (LZERO, usize::MAX));
        for v in 0..self.entry.len() {
            let g = self.incoming_group[v];
            let best = if g < v {
                // Same incoming links as instance g: same best, already found.
                group_best[g]
            } else {
                let mut best = (LZERO, usize::MAX);
                for &(u, sw) in &self.incoming[v] {
                    let xs = self.exit[u].0;
                    let c = xs + sw + pen;
                    let take = (xs > LSMALL) & (c > best.0);
                    best = (if take { c } else { best.0 }, if take { u } else { best.1 });
                }
                group_best[v] = best;
                best
            };
            self.entry[v] = if best.0 > LSMALL {
                (best.0, record_for(&mut self.records, best.1, t, &self.exit, &mut made))
            } else {
                (LZERO, NONE)
            };
        }
        self.buf_made = made;
        self.buf_entry = group_best;
    }

    /// The record of instance `u` ending at frame `t`, created once per frame.
    fn record_for(&mut self, u: usize, t: u32, exits: &[(f64, u32)], made: &mut [u32]) -> u32 {
        record_for(&mut self.records, u, t, exits, made)
    }

    /// Emits the segments every live token agrees on.
    fn partial_traceback(&mut self) {
        // The common ancestor of a set of records does not depend on the order
        // they are met in or on repeats, so the live tokens are walked as they
        // lie. Repeats of the current common record are skipped at once (many
        // tokens share a history), and the walk stops as soon as the common
        // record is the committed one (or NONE, which means the same: nothing
        // new to commit), which is the usual case.
        let mut common: Option<u32> = None;
        // With a decision margin only the paths near the best have a say.
        let floor = match self.cfg.decision_margin {
            Some(m) => {
                let best = self.score.iter().chain(self.entry.iter().map(|(s, _)| s)).fold(LZERO, |a, &b| a.max(b));
                (best - m).max(LSMALL)
            }
            None => LSMALL,
        };
        let live = self
            .score
            .iter()
            .zip(&self.rec)
            .filter(|(s, _)| **s > floor)
            .map(|(_, r)| *r)
            .chain(self.entry.iter().filter(|(s, _)| *s > floor).map(|(_, r)| *r));
        for r in live {
            let c = match common {
                None => r,
                Some(c) if c == r => continue,
                Some(c) => self.common_ancestor(c, r),
            };
            common = Some(c);
            if c == self.committed || c == NONE {
                break;
            }
        }
        if let Some(c) = common {
            if c != NONE && c != self.committed {
                if floor > LSMALL {
                    // The far paths that disagree can no longer be the answer
                    // (and the kept ones may not reach the network's end).
                    self.forced = true;
                    self.keep_descendants_of(c);
                }
                self.commit(c);
            }
        }
        if let Some(lat) = self.cfg.max_latency {
            if self.frames.saturating_sub(self.committed_end) > lat {
                self.force_decision(lat);
            }
        }
        if self.records.len() > 4096 + 2 * self.live_after_gc {
            self.gc();
        }
    }

    fn depth(&self, mut r: u32) -> usize {
        let mut d = 0;
        while r != NONE && r != self.committed {
            d += 1;
            r = self.records[r as usize].prev;
        }
        d
    }

    fn common_ancestor(&self, a: u32, b: u32) -> u32 {
        let (mut a, mut b) = (a, b);
        let (mut da, mut db) = (self.depth(a), self.depth(b));
        while da > db {
            a = self.records[a as usize].prev;
            da -= 1;
        }
        while db > da {
            b = self.records[b as usize].prev;
            db -= 1;
        }
        while a != b {
            if a == NONE || a == self.committed {
                return self.committed;
            }
            a = self.records[a as usize].prev;
            b = self.records[b as usize].prev;
        }
        a
    }

    /// Emits the segments from the last committed record up to `upto`.
    fn commit(&mut self, upto: u32) {
        let chain = self.chain(upto);
        for seg in chain {
            self.ready.push(seg);
        }
        self.committed_end = self.records[upto as usize].end as usize + 1;
        // Cut history below the committed record: it is no longer needed.
        self.records[upto as usize].prev = NONE;
        self.committed = upto;
    }

    /// Segments of the records from the committed one (exclusive) to `r`.
    fn chain(&self, mut r: u32) -> Vec<Segment> {
        let mut recs = Vec::new();
        while r != NONE && r != self.committed {
            recs.push(r);
            r = self.records[r as usize].prev;
        }
        recs.reverse();
        let mut out = Vec::with_capacity(recs.len());
        let mut prev: Option<Record> =
            if self.committed == NONE { None } else { Some(self.records[self.committed as usize]) };
        for id in recs {
            let rec = self.records[id as usize];
            let inst = rec.inst as usize;
            // The entry: the scaled grammar weight of the link taken and the
            // insertion penalty (HVite's label scores include both).
            let (start, prev_score, entry) = match prev {
                None => (0usize, 0.0, self.cfg.grammar_scale * self.net.start[inst] + self.cfg.insertion_penalty),
                Some(p) => {
                    let w =
                        self.net.successors[p.inst as usize].iter().find(|(v, _)| *v == inst).map_or(0.0, |(_, w)| *w);
                    (p.end as usize + 1, p.score, self.cfg.grammar_scale * w + self.cfg.insertion_penalty)
                }
            };
            let entry_score = prev_score + entry;
            let end = rec.end as usize;
            // Tee passages take no frame: they leave no segment.
            if end + 1 > start {
                out.push(Segment {
                    label: self.net.instances[inst].label.clone(),
                    start,
                    end,
                    score: if self.entry_in_scores { rec.score - prev_score } else { rec.score - entry_score },
                });
            }
            prev = Some(rec);
        }
        out
    }

    /// Commits the best token's undecided records that ended more than `lat`
    /// frames ago, and drops every token that does not descend from them.
    fn force_decision(&mut self, lat: usize) {
        let mut best = (LZERO, NONE);
        for (s, r) in self.score.iter().zip(&self.rec) {
            if *s > best.0 {
                best = (*s, *r);
            }
        }
        // The newest record on the best path that ended more than `lat`
        // frames ago: it and the older ones are due. The bound is on the wait
        // after a segment's end, not on the segment's length: a long grasp
        // is not cut short.
        let mut r = best.1;
        let mut due = NONE;
        while r != NONE && r != self.committed {
            if self.frames.saturating_sub(self.records[r as usize].end as usize + 1) > lat {
                due = r;
                break;
            }
            r = self.records[r as usize].prev;
        }
        if due == NONE {
            return;
        }
        self.forced = true;
        self.keep_descendants_of(due);
        self.commit(due);
    }

    /// Drops every live token whose history does not pass through record
    /// `r` (one after the committed record): the decision for `r` is then
    /// the only one left.
    fn keep_descendants_of(&mut self, r: u32) {
        let descends = |this: &Self, mut x: u32| {
            while x != NONE && x != this.committed {
                if x == r {
                    return true;
                }
                x = this.records[x as usize].prev;
            }
            false
        };
        for k in 0..self.score.len() {
            if self.score[k] > LSMALL && !descends(self, self.rec[k]) {
                self.score[k] = LZERO;
            }
        }
        for k in 0..self.entry.len() {
            if self.entry[k].0 > LSMALL && !descends(self, self.entry[k].1) {
                self.entry[k] = (LZERO, NONE);
            }
        }
    }

    /// Drops records no live token can reach and renumbers the rest.
    fn gc(&mut self) {
        let n = self.records.len();
        let mut keep = vec![false; n];
        let mark = |mut r: u32, keep: &mut Vec<bool>, recs: &Vec<Record>| {
            while r != NONE && !keep[r as usize] {
                keep[r as usize] = true;
                r = recs[r as usize].prev;
            }
        };
        for (s, r) in self.score.iter().zip(&self.rec) {
            if *s > LSMALL {
                mark(*r, &mut keep, &self.records);
            }
        }
        for (s, r) in self.entry.iter().chain(self.exit.iter()) {
            if *s > LSMALL {
                mark(*r, &mut keep, &self.records);
            }
        }
        if self.committed != NONE {
            keep[self.committed as usize] = true;
        }
        let mut map = vec![NONE; n];
        let mut out = Vec::with_capacity(keep.iter().filter(|k| **k).count() * 2 + 64);
        for (i, rec) in self.records.iter().enumerate() {
            if keep[i] {
                map[i] = out.len() as u32;
                out.push(*rec);
            }
        }
        let remap = |r: u32| if r == NONE { NONE } else { map[r as usize] };
        for rec in &mut out {
            rec.prev = remap(rec.prev);
        }
        for (s, r) in self.score.iter().zip(self.rec.iter_mut()) {
            *r = if *s > LSMALL { remap(*r) } else { NONE };
        }
        for (s, r) in self.entry.iter_mut().chain(self.exit.iter_mut()) {
            *r = if *s > LSMALL { remap(*r) } else { NONE };
        }
        self.committed = remap(self.committed);
        self.records = out;
        self.live_after_gc = self.records.len();
    }

    /// Segments that have become certain since the last call.
    pub fn take_ready(&mut self) -> Vec<Segment> {
        std::mem::take(&mut self.ready)
    }

    /// Ends decoding: traces back the best path that may end the network and
    /// returns the segments not yet taken, with the total score.
    pub fn finish(mut self) -> Result<(Vec<Segment>, f64), DecodeError> {
        let mut best = (LZERO, usize::MAX);
        for (u, &(x, _)) in self.exit.iter().enumerate() {
            let w = self.net.end[u];
            if x > LSMALL && w > LSMALL {
                let s = x + self.cfg.grammar_scale * w;
                if s > best.0 {
                    best = (s, u);
                }
            }
        }
        let t = self.frames.saturating_sub(1) as u32;
        let (u, score, prev) = if best.1 != usize::MAX {
            let (score, prev) = self.exit[best.1];
            (best.1, score, prev)
        } else if self.forced {
            // A forced decision (latency bound) may have committed to a path
            // that cannot complete the grammar by the last frame. Rather than
            // lose the recording, end it in the best token's current model.
            let mut tok = (LZERO, usize::MAX, NONE);
            for (v, inst) in self.inst.iter().enumerate() {
                for k in inst.tok..inst.tok + self.trans[inst.model].n {
                    if self.score[k] > tok.0 {
                        tok = (self.score[k], v, self.rec[k]);
                    }
                }
            }
            if tok.1 == usize::MAX {
                return Err(DecodeError::NoPath(self.frames));
            }
            best.0 = tok.0;
            (tok.1, tok.0, tok.2)
        } else {
            return Err(DecodeError::NoPath(self.frames));
        };
        self.records.push(Record { inst: u as u32, end: t, score, prev });
        let last = (self.records.len() - 1) as u32;
        let mut out = std::mem::take(&mut self.ready);
        out.extend(self.chain(last));
        Ok((out, best.0))
    }
}

/// A decoder for a whole recording: nothing is decided before its end.
fn batch_decoder<'a>(set: &'a ModelSet, net: &'a Network, cfg: &DecodeConfig) -> Result<Decoder<'a>, DecodeError> {
    Decoder::new(set, net, DecodeConfig { max_latency: None, decision_margin: None, ..cfg.clone() })
}

/// Decodes a whole observation matrix.
pub fn decode(set: &ModelSet, net: &Network, obs: &ObsMatrix, cfg: &DecodeConfig) -> Result<Decoded, DecodeError> {
    if obs.is_empty() {
        return Err(DecodeError::NoPath(0));
    }
    let mut d = batch_decoder(set, net, cfg)?;
    for x in obs.frames() {
        d.push(x)?;
    }
    let (segments, score) = d.finish()?;
    Ok(Decoded { segments, score })
}

/// Decodes an observation matrix recorded with gaps: `missing[t]` frames of
/// missing time come before observed frame `t` (a shorter `missing` means
/// none for the frames past its end). The gaps are decoded as time without
/// observations ([`Decoder::push_missing`]), so a grasp that falls mostly
/// into a pause still has the time its model needs, and the segments are
/// returned in observed frames: each covers the observed frames of its span,
/// a segment that covered missing time only is dropped, and the two beside
/// it are merged when they have one label. Without missing time it is
/// [`decode`].
pub fn decode_with_missing(
    set: &ModelSet,
    net: &Network,
    obs: &ObsMatrix,
    missing: &[usize],
    cfg: &DecodeConfig,
) -> Result<Decoded, DecodeError> {
    if missing.iter().all(|&m| m == 0) {
        return decode(set, net, obs, cfg);
    }
    if obs.is_empty() {
        return Err(DecodeError::NoPath(0));
    }
    let mut d = batch_decoder(set, net, cfg)?;
    // The position of each observed frame in the decoded sequence.
    let mut at = Vec::with_capacity(obs.len());
    let mut pos = 0usize;
    for (t, x) in obs.frames().enumerate() {
        for _ in 0..missing.get(t).copied().unwrap_or(0) {
            d.push_missing()?;
            pos += 1;
        }
        d.push(x)?;
        at.push(pos);
        pos += 1;
    }
    let (segments, score) = d.finish()?;
    Ok(Decoded { segments: to_observed(&segments, &at), score })
}

/// Segments over a sequence with missing frames mapped onto the observed
/// frames, whose positions in that sequence `at` holds (rising).
fn to_observed(segments: &[Segment], at: &[usize]) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::with_capacity(segments.len());
    // Whether a segment was dropped since the last one kept: only then do
    // two of one label meet (the decoder may give A A on its own).
    let mut dropped = false;
    for s in segments {
        let Some(o) = observed_span(s, at) else {
            dropped = true;
            continue;
        };
        let merge = std::mem::take(&mut dropped);
        match out.last_mut() {
            Some(prev) if merge && prev.label == s.label => {
                prev.end = o.end;
                prev.score += s.score;
            }
            _ => out.push(o),
        }
    }
    out
}

/// One segment over a sequence with missing frames, on the observed frames
/// whose positions in that sequence `at` holds (rising): the observed frames
/// of its span, `None` when it covers missing time only. What a streaming
/// caller maps each final segment with.
pub fn observed_span(s: &Segment, at: &[usize]) -> Option<Segment> {
    let first = at.partition_point(|&p| p < s.start);
    let past = at.partition_point(|&p| p <= s.end);
    (first < past).then(|| Segment { label: s.label.clone(), start: first, end: past - 1, score: s.score })
}

/// Forced alignment (HVite -a): the best segmentation of `obs` into exactly
/// the models of `labels`, in order, each segment with its log-likelihood.
pub fn force_align(set: &ModelSet, labels: &[String], obs: &ObsMatrix) -> Result<Decoded, DecodeError> {
    let net = Network::linear(labels, set)?;
    decode(set, &net, obs, &DecodeConfig::default())
}

/// The emitting state (HTK numbering, from 1) of every frame on the best path
/// within each segment: the state-level path the app shows.
pub fn state_path(set: &ModelSet, segments: &[Segment], obs: &ObsMatrix) -> Vec<usize> {
    let mut out = Vec::with_capacity(obs.len());
    for s in segments {
        let path = set
            .index_of(&s.label)
            .and_then(|m| viterbi_model(set, m, obs, s.start, s.end))
            .map(|(p, _)| p.into_iter().map(|j| j + 1).collect::<Vec<_>>())
            .unwrap_or_else(|| vec![0; s.len()]);
        out.extend(path);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::grammar::Grammar;
    use crate::model::network::LinkWeights;
    use crate::model::{ClassDef, ClassInventory, ClassRole, Gaussian, Hmm, Mixture, Topology};

    /// Three 1-D models with two states each.
    fn set3() -> ModelSet {
        let inv = ClassInventory {
            classes: ["A", "B", "C"]
                .iter()
                .map(|n| ClassDef { name: n.to_string(), role: ClassRole::Grasp, description: String::new() })
                .collect(),
        };
        // A and B are left-to-right; C is ergodic with three states, so the
        // decoder's dense path is checked too.
        let means = [vec![0.0, 1.0], vec![5.0, 6.0], vec![-5.0, -3.0, -4.0]];
        let models = ["A", "B", "C"]
            .iter()
            .zip(means)
            .map(|(n, mu)| {
                let topo = if mu.len() == 3 {
                    Topology::Ergodic { states: 3 }
                } else {
                    Topology::LeftToRight { states: 2, skip: false }
                };
                let mut h = Hmm::new(*n, &topo, &Gaussian::new(vec![0.0], vec![1.0]));
                for (j, m) in mu.iter().enumerate() {
                    h.states[j] = Mixture::single(Gaussian::new(vec![*m], vec![1.5]));
                }
                if mu.len() == 3 {
                    // Unequal transitions so that ties are rare.
                    crate::model::hmm::fixtures::set_unequal_ergodic_3(&mut h);
                }
                h
            })
            .collect();
        ModelSet { models, inventory: inv, var_floor: None }
    }

    /// Brute force over every label sequence the grammar accepts up to a length,
    /// and every state path: the best total score.
    fn brute_best(set: &ModelSet, seqs: &[Vec<&str>], obs: &[f64]) -> f64 {
        let mut best = f64::NEG_INFINITY;
        for seq in seqs {
            // Viterbi over the chain by exhaustive recursion.
            fn rec(set: &ModelSet, seq: &[&str], obs: &[f64], t: usize, k: usize, s: usize, acc: f64, best: &mut f64) {
                let m = set.get(seq[k]).unwrap();
                let n = m.num_emitting();
                for next in 1..=n + 1 {
                    let a = m.trans.get(s, next);
                    if a <= 0.0 {
                        continue;
                    }
                    if next == n + 1 {
                        if k + 1 == seq.len() {
                            if t == obs.len() && acc + a.ln() > *best {
                                *best = acc + a.ln();
                            }
                        } else {
                            rec(set, seq, obs, t, k + 1, 0, acc + a.ln(), best);
                        }
                    } else if t < obs.len() {
                        let b = m.states[next - 1].log_pdf(&[obs[t]]);
                        rec(set, seq, obs, t + 1, k, next, acc + a.ln() + b, best);
                    }
                }
            }
            rec(set, seq, obs, 0, 0, 0, 0.0, &mut best);
        }
        best
    }

    #[test]
    fn viterbi_matches_brute_force() {
        let set = set3();
        let g = Grammar::parse("(A | B | C)+", &["A", "B", "C"]).unwrap();
        let net = Network::compile(&g, &set, LinkWeights::Flat).unwrap();
        let obs_v = [0.2, 0.9, 5.5, 6.1, 5.9, -4.0, -3.5, 0.5, 0.8];
        let obs = ObsMatrix::from_flat(1, obs_v.to_vec()).unwrap();
        let d = decode(&set, &net, &obs, &DecodeConfig::default()).unwrap();
        // All sequences of length 1..=4 over {A,B,C}.
        let names = ["A", "B", "C"];
        let mut seqs: Vec<Vec<&str>> = Vec::new();
        for len in 1..=4 {
            for code in 0..3usize.pow(len) {
                let mut c = code;
                let mut s = Vec::new();
                for _ in 0..len {
                    s.push(names[c % 3]);
                    c /= 3;
                }
                seqs.push(s);
            }
        }
        let best = brute_best(&set, &seqs, &obs_v);
        assert!((d.score - best).abs() < 1e-9, "{} vs {}", d.score, best);
        let labels: Vec<&str> = d.segments.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["A", "B", "C", "A"]);
        // The segments tile the frames and their scores add up to the total.
        assert_eq!(d.segments[0].start, 0);
        assert_eq!(d.segments.last().unwrap().end, obs_v.len() - 1);
        for w in d.segments.windows(2) {
            assert_eq!(w[0].end + 1, w[1].start);
        }
        let sum: f64 = d.segments.iter().map(|s| s.score).sum();
        assert!((sum - d.score).abs() < 1e-9);
    }

    #[test]
    fn hvite_scores_add_the_entry_penalty_to_each_segment() {
        let set = set3();
        let g = Grammar::parse("(A | B | C)+", &["A", "B", "C"]).unwrap();
        let net = Network::compile(&g, &set, LinkWeights::Flat).unwrap();
        let obs = ObsMatrix::from_flat(1, vec![0.2, 0.9, 5.5, 6.1, 5.9, -4.0, -3.5, 0.5, 0.8]).unwrap();
        let cfg = DecodeConfig { insertion_penalty: -0.5, ..DecodeConfig::default() };
        let run = |hvite: bool| {
            let mut d = Decoder::new(&set, &net, cfg.clone()).unwrap();
            d.scores_include_entry(hvite);
            for x in obs.frames() {
                d.push(x).unwrap();
            }
            d.finish().unwrap()
        };
        let (model, total) = run(false);
        let (hvite, total2) = run(true);
        assert_eq!(total, total2);
        assert_eq!(model.len(), hvite.len());
        for (m, h) in model.iter().zip(&hvite) {
            assert_eq!((m.start, m.end), (h.start, h.end));
            assert!((h.score - (m.score - 0.5)).abs() < 1e-9, "{} vs {}", h.score, m.score);
        }
        // HVite's scores add up to the path's total (flat grammar: no end weight).
        let sum: f64 = hvite.iter().map(|s| s.score).sum();
        assert!((sum - total).abs() < 1e-9);
    }

    #[test]
    fn insertion_penalty_reduces_segments() {
        let set = set3();
        let g = Grammar::parse("(A | B | C)+", &["A", "B", "C"]).unwrap();
        let net = Network::compile(&g, &set, LinkWeights::Flat).unwrap();
        let obs = ObsMatrix::from_flat(1, vec![0.0, 1.0, 5.0, 6.0, 0.0, 1.0, 5.0, 6.0, 0.0, 1.0]).unwrap();
        let free = decode(&set, &net, &obs, &DecodeConfig::default()).unwrap();
        let pen = decode(&set, &net, &obs, &DecodeConfig { insertion_penalty: -1000.0, ..Default::default() }).unwrap();
        assert!(pen.segments.len() < free.segments.len(), "{} vs {}", pen.segments.len(), free.segments.len());
    }

    #[test]
    fn forced_alignment_follows_the_transcription() {
        let set = set3();
        let obs = ObsMatrix::from_flat(1, vec![0.0, 1.0, 1.1, 5.0, 6.0, -5.0, -3.0]).unwrap();
        let labels: Vec<String> = ["A", "B", "C"].iter().map(|s| s.to_string()).collect();
        let d = force_align(&set, &labels, &obs).unwrap();
        let got: Vec<(&str, usize, usize)> = d.segments.iter().map(|s| (s.label.as_str(), s.start, s.end)).collect();
        assert_eq!(got, [("A", 0, 2), ("B", 3, 4), ("C", 5, 6)]);
        let path = state_path(&set, &d.segments, &obs);
        assert_eq!(path, [1, 2, 2, 1, 2, 1, 2]);
        // Too short: A and B need two frames each, C one.
        let short = ObsMatrix::from_flat(1, vec![0.0; 4]).unwrap();
        assert!(matches!(force_align(&set, &labels, &short), Err(DecodeError::NoPath(_))));
    }

    #[test]
    fn missing_time_gives_the_models_their_frames_and_segments_stay_on_observed_frames() {
        let set = set3();
        let labels: Vec<String> = ["A", "B", "C"].iter().map(|s| s.to_string()).collect();
        let net = Network::linear(&labels, &set).unwrap();
        let cfg = DecodeConfig::default();
        let span = |d: &Decoded| d.segments.iter().map(|s| (s.label.clone(), s.start, s.end)).collect::<Vec<_>>();
        let obs = ObsMatrix::from_flat(1, vec![0.0, 5.0, -5.0]).unwrap();
        // Three observed frames are too few for A and B (two states each) and C.
        assert!(matches!(decode(&set, &net, &obs, &cfg), Err(DecodeError::NoPath(_))));
        assert!(matches!(decode_with_missing(&set, &net, &obs, &[], &cfg), Err(DecodeError::NoPath(_))));
        // A frame of missing time before frames 1 and 2: A and B each take one
        // observed frame and one missing.
        let d = decode_with_missing(&set, &net, &obs, &[0, 1, 1], &cfg).unwrap();
        let s = |l: &str, a, b| (l.to_string(), a, b);
        assert_eq!(span(&d), [s("A", 0, 0), s("B", 1, 1), s("C", 2, 2)]);
        // The missing frames add only their transitions to the score: the
        // observed frames' log-likelihoods under the states they fall in.
        let g = |x: f64, m: f64| Gaussian::new(vec![m], vec![1.5]).log_pdf(&[x]);
        let observed = g(0.0, 0.0) + g(5.0, 5.0) + g(-5.0, -5.0);
        assert!(d.score.is_finite() && d.score < observed, "{} vs {observed}", d.score);
        // B only in missing time: it is dropped, and A and C cover the frames.
        let obs = ObsMatrix::from_flat(1, vec![0.0, 1.0, -5.0]).unwrap();
        let d = decode_with_missing(&set, &net, &obs, &[0, 0, 2], &cfg).unwrap();
        assert_eq!(span(&d), [s("A", 0, 1), s("C", 2, 2)]);
        // Two segments of one label stay two unless a dropped one stood between.
        let seg = |l: &str, a, b| Segment::new(l, a, b);
        let at = [0, 1, 4, 5];
        let kept = to_observed(&[seg("A", 0, 0), seg("A", 1, 1), seg("B", 2, 3), seg("A", 4, 5)], &at);
        assert_eq!(
            kept.iter().map(|x| (x.label.as_str(), x.start, x.end)).collect::<Vec<_>>(),
            [("A", 0, 0), ("A", 1, 3)]
        );
        // Without missing time it is plain decoding.
        let obs = ObsMatrix::from_flat(1, vec![0.0, 1.0, 1.1, 5.0, 6.0, -5.0, -3.0]).unwrap();
        assert_eq!(
            decode_with_missing(&set, &net, &obs, &[0; 7], &cfg).unwrap(),
            decode(&set, &net, &obs, &cfg).unwrap()
        );
    }

    #[test]
    fn streaming_emits_early_and_equals_batch() {
        let set = set3();
        let g = Grammar::parse("(A | B | C)+", &["A", "B", "C"]).unwrap();
        let net = Network::compile(&g, &set, LinkWeights::Flat).unwrap();
        let mut v = Vec::new();
        for k in 0..200 {
            let base = [0.5, 5.5, -4.0][k / 10 % 3];
            v.push(base + ((k * 7919) % 13) as f64 * 0.05);
        }
        let obs = ObsMatrix::from_flat(1, v).unwrap();
        let batch = decode(&set, &net, &obs, &DecodeConfig::default()).unwrap();
        let mut dec = Decoder::new(&set, &net, DecodeConfig::default()).unwrap();
        let mut streamed = Vec::new();
        let mut early = 0;
        for x in obs.frames() {
            dec.push(x).unwrap();
            let r = dec.take_ready();
            early += r.len();
            streamed.extend(r);
        }
        let (rest, score) = dec.finish().unwrap();
        streamed.extend(rest);
        assert!(early > batch.segments.len() / 2, "only {early} of {} segments came early", batch.segments.len());
        assert_eq!(streamed, batch.segments);
        assert!((score - batch.score).abs() < 1e-9);
    }
    /// Random models: chain (left-to-right, random stay/advance/exit), one
    /// with skips (predecessor lists), one ergodic (dense), one chain whose
    /// entry goes to two states (and for odd seeds also straight to the
    /// exit, a tee model); 2-D Gaussians.
    fn random_set(seed: u64) -> ModelSet {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let names = ["A", "B", "C", "D", "E"];
        let inv = ClassInventory {
            classes: names
                .iter()
                .map(|n| ClassDef { name: n.to_string(), role: ClassRole::Grasp, description: String::new() })
                .collect(),
        };
        let models = names
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let n = rng.random_range(2..6);
                let topo = match k {
                    2 => Topology::LeftToRight { states: n, skip: true },
                    3 => Topology::Ergodic { states: n },
                    _ => Topology::LeftToRight { states: n, skip: false },
                };
                let mut h = Hmm::new(*name, &topo, &Gaussian::new(vec![0.0; 2], vec![1.0; 2]));
                for j in 0..n {
                    let mean = vec![rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
                    let var = vec![rng.random_range(0.3..2.0), rng.random_range(0.3..2.0)];
                    h.states[j] = Mixture::single(Gaussian::new(mean, var));
                }
                // Random weights on the links the topology has.
                let size = h.trans.size();
                for i in 0..size - 1 {
                    for j in 0..size {
                        if h.trans.get(i, j) > 0.0 {
                            h.trans.set(i, j, rng.random_range(0.05..1.0));
                        }
                    }
                }
                if k == 4 {
                    h.trans.set(0, 2, 0.4);
                    if seed % 2 == 1 {
                        // A tee model: the network's multi-round entry propagation.
                        h.trans.set(0, size - 1, 0.2);
                    }
                }
                h.trans.normalise();
                h
            })
            .collect();
        ModelSet { models, inventory: inv, var_floor: None }
    }

    fn decode_paths(set: &ModelSet, net: &Network, obs: &ObsMatrix, cfg: &DecodeConfig, generic: bool) -> Decoded {
        let mut d = Decoder::new(set, net, cfg.clone()).unwrap();
        d.generic = generic;
        let mut segments = Vec::new();
        for x in obs.frames() {
            d.push(x).unwrap();
            segments.extend(d.take_ready());
        }
        let (rest, score) = d.finish().unwrap();
        segments.extend(rest);
        Decoded { segments, score }
    }

    #[test]
    fn specialised_token_passing_equals_the_general_loop() {
        use rand::{Rng, SeedableRng};
        for seed in 0..20u64 {
            let set = random_set(seed);
            assert!(set.models.iter().enumerate().all(|(k, m)| {
                let tr = LogTrans::new(&set, k);
                match k {
                    2 => tr.chain.is_none() || m.num_emitting() <= 2,
                    3 => tr.dense.is_some() || m.num_emitting() <= 2,
                    _ => tr.chain.is_some(),
                }
            }));
            let names: Vec<&str> = set.models.iter().map(|m| m.name.as_str()).collect();
            let g = Grammar::parse("(A | B | C | D | E)+", &names).unwrap();
            let net = Network::compile(&g, &set, LinkWeights::Flat).unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1000 + seed);
            let v: Vec<f64> = (0..2 * 300).map(|_| rng.random_range(-4.0..4.0)).collect();
            let obs = ObsMatrix::from_flat(2, v).unwrap();
            for cfg in [
                DecodeConfig::default(),
                DecodeConfig { insertion_penalty: -3.0, grammar_scale: 1.5, ..Default::default() },
                DecodeConfig { beam: Some(40.0), ..Default::default() },
            ] {
                let fast = decode_paths(&set, &net, &obs, &cfg, false);
                let general = decode_paths(&set, &net, &obs, &cfg, true);
                assert_eq!(fast.segments, general.segments, "seed {seed}, {cfg:?}");
                assert_eq!(fast.score.to_bits(), general.score.to_bits(), "seed {seed}, {cfg:?}");
            }
        }
    }
}
