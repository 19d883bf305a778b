//! Forward-backward over a composite model (a chain of models, as HTK's HERest
//! builds one from a transcription), with Baum-Welch accumulation.
//!
//! Everything is in the log domain, log-additions through the table-based
//! [`super::gaussian::log_add_fast`]. A composite position is one model of the
//! chain; entry and exit states are non-emitting, so a model whose entry links
//! straight to its exit (a "tee" model) may be passed in zero frames.
//!
//! Notation, for positions `k = 0..K` and frames `t = 0..T`:
//! - `enter[t][k]`: log P(o_0..o_{t-1}, at the entry of position k with o_t next);
//!   `enter[T][K]` is the total likelihood P.
//! - `alpha[t][k,j]`: log P(o_0..o_t, in emitting state j of position k at t).
//! - `beta[t][k,i]`: log P(o_{t+1}..o_{T-1} | in state i of position k at t).
//! - `bent[t][k]`: log P(o_t..o_{T-1} | at the entry of position k with o_t next).

use super::emission::EmissionTable;
use super::gaussian::{log_add_fast as log_add, LSMALL, LZERO};
use super::hmm::ModelSet;
use super::logtrans::LogTrans;
use super::obs::ObsMatrix;

/// Contributions to the statistics smaller than `exp(NEGLIGIBLE)` of a frame
/// are skipped: they are below the resolution of an f64 sum of occupancies
/// (e^-40 is 4e-18, under f64's 2.2e-16 relative precision), so skipping them
/// saves most of the `exp` calls without changing any sum that matters.
const NEGLIGIBLE: f64 = -40.0;

/// Sufficient statistics of one state.
#[derive(Debug, Clone, PartialEq)]
pub struct StateAcc {
    /// Total occupancy of the state.
    pub occ: f64,
    /// Occupancy of each mixture component.
    pub comp_occ: Vec<f64>,
    /// Per component: Σ γ (x - μ_old).
    pub s1: Vec<Vec<f64>>,
    /// Per component: Σ γ (x - μ_old)².
    pub s2: Vec<Vec<f64>>,
}

/// Sufficient statistics of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelAcc {
    /// Per emitting state.
    pub states: Vec<StateAcc>,
    /// Expected transition counts, `(N+2) x (N+2)`, row-major.
    pub trans: Vec<f64>,
    /// The number of utterances in which the model occurred.
    pub examples: usize,
}

/// Statistics summed over utterances.
#[derive(Debug, Clone, PartialEq)]
pub struct Accumulators {
    /// One per model of the set, in order.
    pub models: Vec<ModelAcc>,
    /// Σ log P over the utterances accumulated.
    pub log_prob: f64,
    /// Frames accumulated.
    pub frames: usize,
    /// Utterances accumulated.
    pub utterances: usize,
}

impl Accumulators {
    /// Zeroed statistics shaped like `set`.
    pub fn new(set: &ModelSet) -> Self {
        let d = set.dim();
        let models = set
            .models
            .iter()
            .map(|m| {
                let n = m.trans.size();
                ModelAcc {
                    states: m
                        .states
                        .iter()
                        .map(|st| StateAcc {
                            occ: 0.0,
                            comp_occ: vec![0.0; st.len()],
                            s1: vec![vec![0.0; d]; st.len()],
                            s2: vec![vec![0.0; d]; st.len()],
                        })
                        .collect(),
                    trans: vec![0.0; n * n],
                    examples: 0,
                }
            })
            .collect();
        Self { models, log_prob: 0.0, frames: 0, utterances: 0 }
    }

    /// Adds `other` into `self` (same shape).
    pub fn add(&mut self, other: &Accumulators) {
        for (a, b) in self.models.iter_mut().zip(&other.models) {
            for (sa, sb) in a.states.iter_mut().zip(&b.states) {
                sa.occ += sb.occ;
                for (x, y) in sa.comp_occ.iter_mut().zip(&sb.comp_occ) {
                    *x += y;
                }
                for (va, vb) in sa.s1.iter_mut().zip(&sb.s1) {
                    va.iter_mut().zip(vb).for_each(|(x, y)| *x += y);
                }
                for (va, vb) in sa.s2.iter_mut().zip(&sb.s2) {
                    va.iter_mut().zip(vb).for_each(|(x, y)| *x += y);
                }
            }
            a.trans.iter_mut().zip(&b.trans).for_each(|(x, y)| *x += y);
            a.examples += b.examples;
        }
        self.log_prob += other.log_prob;
        self.frames += other.frames;
        self.utterances += other.utterances;
    }
}

/// Why an utterance contributed nothing.
#[derive(Debug, Clone, PartialEq)]
pub enum FbFailure {
    /// Fewer frames than the composite model's minimum duration.
    TooShort {
        /// Frames available.
        frames: usize,
        /// Frames needed.
        needed: usize,
    },
    /// No path through the composite model has non-zero probability.
    NoPath,
    /// The per-frame weights do not fit the utterance (wrong length, or a
    /// negative or non-finite weight).
    BadWeights {
        /// Frames in the utterance.
        frames: usize,
        /// Weights given.
        weights: usize,
    },
}

/// Minimum number of frames a chain of models needs.
pub fn min_duration(set: &ModelSet, positions: &[usize]) -> usize {
    positions.iter().map(|&m| set.models[m].min_duration()).fold(0usize, |a, b| a.saturating_add(b))
}

/// Runs forward-backward of `obs` through the chain `positions` (model indices)
/// and adds the expected statistics to `acc`. Returns log P(obs | chain).
///
/// Statistics are accumulated about each component's current mean, which keeps
/// the variance estimate accurate when means are large relative to spreads.
///
/// `beam` prunes as HTK's HERest `-t` does: in the backward pass, at every
/// frame, β values more than `beam` below that frame's best are dropped, and
/// the forward pass only visits states with a valid β. When pruning leaves no
/// path the beam is doubled, up to three times, and then pruning is switched
/// off for that utterance. `None` computes everything.
pub fn accumulate(
    set: &ModelSet,
    positions: &[usize],
    obs: &ObsMatrix,
    acc: &mut Accumulators,
    beam: Option<f64>,
) -> Result<f64, FbFailure> {
    accumulate_weighted(set, positions, obs, None, acc, beam)
}

/// [`accumulate`] with a weight per frame: every statistic gathered at frame
/// `t` (occupancies, sums, and the transitions leaving frame `t`) is
/// multiplied by `weights[t]`. The alignment itself is unchanged: the
/// forward-backward pass still runs over every frame, so a weight of zero
/// keeps a frame out of the statistics without cutting the utterance (how an
/// unsupervised caller excludes low-confidence segments from adaptation).
/// HTK has no per-frame weight; with `None` (or all ones) this is exactly
/// HERest's accumulation. The returned log P is that of the whole utterance.
///
/// `weights` must have one finite, non-negative entry per frame; anything else
/// is refused as [`FbFailure::BadWeights`] before any statistic is added.
pub fn accumulate_weighted(
    set: &ModelSet,
    positions: &[usize],
    obs: &ObsMatrix,
    weights: Option<&[f64]>,
    acc: &mut Accumulators,
    beam: Option<f64>,
) -> Result<f64, FbFailure> {
    let t_len = obs.len();
    if let Some(w) = weights {
        if w.len() != t_len || w.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(FbFailure::BadWeights { frames: t_len, weights: w.len() });
        }
    }
    let needed = min_duration(set, positions);
    if t_len < needed || positions.is_empty() {
        return Err(FbFailure::TooShort { frames: t_len, needed });
    }
    let chain = Chain::new(set, positions, obs);
    let mut beam = beam;
    for _ in 0..4 {
        match chain.backward(beam) {
            Some(back) => return Ok(chain.forward_accumulate(&back, weights, acc)),
            None => match beam {
                Some(b) => beam = Some(b * 2.0),
                None => return Err(FbFailure::NoPath),
            },
        }
    }
    match chain.backward(None) {
        Some(back) => Ok(chain.forward_accumulate(&back, weights, acc)),
        None => Err(FbFailure::NoPath),
    }
}

/// The composite model of one utterance with its output probabilities.
struct Chain<'a> {
    set: &'a ModelSet,
    positions: &'a [usize],
    obs: &'a ObsMatrix,
    table: EmissionTable,
    trans: Vec<LogTrans>,
    /// Per position: index into `trans` / the table's models.
    pos_u: Vec<usize>,
    /// Per position: offset of its states in the composite; one more at the end.
    cs_off: Vec<usize>,
    total: usize,
    /// log b per frame and table state.
    b: Vec<f64>,
    /// Component log-likelihoods per frame (mixtures only).
    comp_ll: Vec<f64>,
    mixtures: bool,
    /// Per unique model: its emitting-state transitions as linear
    /// probabilities, row-major, for densely connected (ergodic) models.
    dense_lin: Vec<Option<Vec<f64>>>,
}

/// `out[j] = ln Σ_i exp(x_i) a_ij` over a dense `n x n` matrix (`lin` linear,
/// `log` its logs, row-major), computed as one log-sum-exp per column: the
/// terms are scaled by the largest `x_i`, summed linearly, and one logarithm
/// taken. For an ergodic model that is n exps and n logs a frame instead of
/// n² pairwise log-additions. Should a sum underflow although one of its
/// terms is finite (possible only with near-zero transitions), that column is
/// recomputed with pairwise log-additions, so the result is never lost.
fn lse_columns(x: &[f64], lin: &[f64], log: &[f64], scratch: &mut Vec<f64>, out: &mut [f64]) {
    let n = x.len();
    let m = x.iter().copied().fold(LZERO, f64::max);
    out.iter_mut().for_each(|o| *o = LZERO);
    if m <= LSMALL {
        return;
    }
    scratch.clear();
    scratch.extend(x.iter().map(|&xi| if xi > LSMALL { (xi - m).exp() } else { 0.0 }));
    for (j, o) in out.iter_mut().enumerate() {
        let mut sum = 0.0;
        for i in 0..n {
            sum += scratch[i] * lin[i * n + j];
        }
        *o = if sum > 0.0 {
            m + sum.ln()
        } else {
            (0..n)
                .filter(|&i| x[i] > LSMALL && log[i * n + j] > LSMALL)
                .fold(LZERO, |acc, i| log_add(acc, x[i] + log[i * n + j]))
        };
    }
}

/// `out[i] = ln Σ_j a_ij exp(y_j)`: the row-wise counterpart of [`lse_columns`].
fn lse_rows(y: &[f64], lin: &[f64], log: &[f64], scratch: &mut Vec<f64>, out: &mut [f64]) {
    let n = y.len();
    let m = y.iter().copied().fold(LZERO, f64::max);
    out.iter_mut().for_each(|o| *o = LZERO);
    if m <= LSMALL {
        return;
    }
    scratch.clear();
    scratch.extend(y.iter().map(|&yj| if yj > LSMALL { (yj - m).exp() } else { 0.0 }));
    for (i, o) in out.iter_mut().enumerate() {
        let row = &lin[i * n..(i + 1) * n];
        let sum: f64 = row.iter().zip(scratch.iter()).map(|(a, e)| a * e).sum();
        *o = if sum > 0.0 {
            m + sum.ln()
        } else {
            (0..n)
                .filter(|&j| y[j] > LSMALL && log[i * n + j] > LSMALL)
                .fold(LZERO, |acc, j| log_add(acc, y[j] + log[i * n + j]))
        };
    }
}

/// The backward pass's results.
struct Backward {
    /// `beta[t * total + s]`.
    beta: Vec<f64>,
    /// `bent[t * (K + 1) + k]`, for t in 0..=T.
    bent: Vec<f64>,
    log_p: f64,
}

impl<'a> Chain<'a> {
    fn new(set: &'a ModelSet, positions: &'a [usize], obs: &'a ObsMatrix) -> Self {
        let mut uniq: Vec<usize> = positions.to_vec();
        uniq.sort_unstable();
        uniq.dedup();
        let table = EmissionTable::new(set, &uniq);
        let trans: Vec<LogTrans> = uniq.iter().map(|&m| LogTrans::new(set, m)).collect();
        let pos_u: Vec<usize> = positions.iter().map(|m| uniq.binary_search(m).unwrap_or(0)).collect();
        let mut cs_off = Vec::with_capacity(positions.len() + 1);
        let mut total = 0;
        for &u in &pos_u {
            cs_off.push(total);
            total += trans[u].n;
        }
        cs_off.push(total);
        let (s_tab, n_comp) = (table.num_states(), table.num_components());
        let mixtures = n_comp != s_tab;
        let t_len = obs.len();
        let mut b = vec![0.0; t_len * s_tab];
        let mut comp_ll = if mixtures { vec![0.0; t_len * n_comp] } else { Vec::new() };
        let mut scratch = vec![0.0; n_comp];
        for t in 0..t_len {
            table.compute(obs.frame(t), &mut scratch, &mut b[t * s_tab..(t + 1) * s_tab]);
            if mixtures {
                comp_ll[t * n_comp..(t + 1) * n_comp].copy_from_slice(&scratch);
            }
        }
        let dense_lin = trans
            .iter()
            .map(|tr| tr.dense.as_ref().map(|d| d.iter().map(|l| if *l > LSMALL { l.exp() } else { 0.0 }).collect()))
            .collect();
        Self { set, positions, obs, table, trans, pos_u, cs_off, total, b, comp_ll, mixtures, dense_lin }
    }

    #[inline]
    fn bt(&self, t: usize, k: usize, j: usize) -> f64 {
        self.b[t * self.table.num_states() + self.table.offset(self.pos_u[k]) + j]
    }

    /// β and the entry likelihoods, pruned with `beam`; `None` when no path is left.
    fn backward(&self, beam: Option<f64>) -> Option<Backward> {
        let (t_len, k_len, total) = (self.obs.len(), self.positions.len(), self.total);
        let ek = k_len + 1;
        let mut beta = vec![LZERO; t_len * total];
        let mut bent = vec![LZERO; (t_len + 1) * ek];
        // At T: the end is reached, and before it only through tee models.
        bent[t_len * ek + k_len] = 0.0;
        for k in (0..k_len).rev() {
            let tr = &self.trans[self.pos_u[k]];
            let after = bent[t_len * ek + k + 1];
            if tr.tee > LSMALL && after > LSMALL {
                bent[t_len * ek + k] = tr.tee + after;
            }
        }
        let (mut scratch, mut ybuf, mut dense_out) = (Vec::new(), Vec::new(), Vec::new());
        let s_tab = self.table.num_states();
        for t in (0..t_len).rev() {
            let has_next = t + 1 < t_len;
            // Row slices of β at t (written) and t + 1 (read), and of the
            // output probabilities at t and t + 1: the same sums in the same
            // order as indexing the whole arrays, without the index sums.
            let (head, tail) = beta.split_at_mut((t + 1) * total);
            let cur = &mut head[t * total..];
            let next: &[f64] = if has_next { &tail[..total] } else { &[] };
            let b_now = &self.b[t * s_tab..(t + 1) * s_tab];
            let b_next: &[f64] = if has_next { &self.b[(t + 1) * s_tab..(t + 2) * s_tab] } else { &[] };
            let mut best = LZERO;
            for k in 0..k_len {
                let u = self.pos_u[k];
                let tr = &self.trans[u];
                let leave = bent[(t + 1) * ek + k + 1];
                let off = self.cs_off[k];
                let toff = self.table.offset(u);
                let row = &mut cur[off..off + tr.n];
                let (nxt, bn): (&[f64], &[f64]) =
                    if has_next { (&next[off..off + tr.n], &b_next[toff..toff + tr.n]) } else { (&[], &[]) };
                if let (Some(lin), Some(log), true) = (&self.dense_lin[u], &tr.dense, has_next) {
                    ybuf.clear();
                    ybuf.extend(nxt.iter().zip(bn).map(|(&bj, &b)| if bj > LSMALL { b + bj } else { LZERO }));
                    dense_out.resize(tr.n, LZERO);
                    lse_rows(&ybuf, lin, log, &mut scratch, &mut dense_out);
                    for i in 0..tr.n {
                        let ex = if leave > LSMALL && tr.exit[i] > LSMALL { tr.exit[i] + leave } else { LZERO };
                        let s = log_add(ex, dense_out[i]);
                        row[i] = s;
                        best = best.max(s);
                    }
                    continue;
                }
                for (i, slot) in row.iter_mut().enumerate() {
                    let mut s = if leave > LSMALL && tr.exit[i] > LSMALL { tr.exit[i] + leave } else { LZERO };
                    if has_next {
                        for &(j, la) in tr.succs(i) {
                            let bj = nxt[j];
                            if bj > LSMALL {
                                s = log_add(s, la + bn[j] + bj);
                            }
                        }
                    }
                    *slot = s;
                    best = best.max(s);
                }
            }
            if let Some(w) = beam {
                for v in cur[..total].iter_mut() {
                    if *v < best - w {
                        *v = LZERO;
                    }
                }
            }
            // Entries at t, from the last position back (tees chain forwards).
            for k in (0..k_len).rev() {
                let u = self.pos_u[k];
                let tr = &self.trans[u];
                let off = self.cs_off[k];
                let toff = self.table.offset(u);
                let row = &cur[off..off + tr.n];
                let bt = &b_now[toff..toff + tr.n];
                let mut s = LZERO;
                for j in 0..tr.n {
                    let bj = row[j];
                    if bj > LSMALL && tr.entry[j] > LSMALL {
                        s = log_add(s, tr.entry[j] + bt[j] + bj);
                    }
                }
                let after = bent[t * ek + k + 1];
                if tr.tee > LSMALL && after > LSMALL {
                    s = log_add(s, tr.tee + after);
                }
                bent[t * ek + k] = s;
            }
        }
        let log_p = bent[0];
        (log_p > LSMALL).then_some(Backward { beta, bent, log_p })
    }

    /// The forward pass over states with a valid β, accumulating statistics.
    fn forward_accumulate(&self, back: &Backward, weights: Option<&[f64]>, acc: &mut Accumulators) -> f64 {
        let (t_len, k_len, total) = (self.obs.len(), self.positions.len(), self.total);
        let ek = k_len + 1;
        let (beta, bent, log_p) = (&back.beta, &back.bent, back.log_p);
        let (s_tab, n_comp) = (self.table.num_states(), self.table.num_components());
        let mut alpha_prev = vec![LZERO; total];
        let mut alpha = vec![LZERO; total];
        let (mut scratch, mut dense_out) = (Vec::new(), Vec::new());
        let mut enter = vec![LZERO; ek];
        for &m in dedup(self.positions).iter() {
            acc.models[m].examples += 1;
        }
        for t in 0..=t_len {
            // Entries at t: from exits at t-1 and through tee models.
            for k in 0..=k_len {
                let mut e = if t == 0 && k == 0 { 0.0 } else { LZERO };
                if k > 0 {
                    let tr = &self.trans[self.pos_u[k - 1]];
                    if t > 0 {
                        let a = &alpha_prev[self.cs_off[k - 1]..self.cs_off[k]];
                        for (i, &ai) in a.iter().enumerate() {
                            if ai > LSMALL && tr.exit[i] > LSMALL {
                                e = log_add(e, ai + tr.exit[i]);
                            }
                        }
                    }
                    if tr.tee > LSMALL && enter[k - 1] > LSMALL {
                        e = log_add(e, enter[k - 1] + tr.tee);
                    }
                }
                enter[k] = e;
            }
            // Tee passages at t.
            for k in 0..k_len {
                let tr = &self.trans[self.pos_u[k]];
                let after = bent[t * ek + k + 1];
                if tr.tee > LSMALL && enter[k] > LSMALL && after > LSMALL {
                    let lx = enter[k] + tr.tee + after - log_p;
                    if lx > NEGLIGIBLE {
                        let n_all = tr.n + 2;
                        acc.models[self.positions[k]].trans[n_all - 1] += lx.exp();
                    }
                }
            }
            if t == t_len {
                break;
            }
            let x = self.obs.frame(t);
            // The frame's weight; multiplying by 1.0 is exact, so unweighted
            // accumulation gives the same bits as before weights existed.
            let w = weights.map_or(1.0, |w| w[t]);
            for k in 0..k_len {
                let u = self.pos_u[k];
                let tr = &self.trans[u];
                let off = self.cs_off[k];
                let m = self.positions[k];
                let n_all = tr.n + 2;
                let en = enter[k];
                let leave = bent[(t + 1) * ek + k + 1];
                let dense = match (&self.dense_lin[u], &tr.dense, t > 0) {
                    (Some(lin), Some(log), true) => {
                        dense_out.resize(tr.n, LZERO);
                        lse_columns(&alpha_prev[off..off + tr.n], lin, log, &mut scratch, &mut dense_out);
                        true
                    }
                    _ => false,
                };
                for j in 0..tr.n {
                    let bb = beta[t * total + off + j];
                    if bb <= LSMALL {
                        alpha[off + j] = LZERO;
                        continue;
                    }
                    let mut s = if en > LSMALL && tr.entry[j] > LSMALL { en + tr.entry[j] } else { LZERO };
                    if dense {
                        s = log_add(s, dense_out[j]);
                    } else if t > 0 {
                        for &(i, la) in tr.preds(j) {
                            let ai = alpha_prev[off + i];
                            if ai > LSMALL {
                                s = log_add(s, ai + la);
                            }
                        }
                    }
                    let bj = self.bt(t, k, j);
                    let a = if s > LSMALL { s + bj } else { LZERO };
                    alpha[off + j] = a;
                    if a <= LSMALL {
                        continue;
                    }
                    let lg = a + bb - log_p;
                    if lg < NEGLIGIBLE {
                        // Every path through this state and frame together has
                        // less than e^-40 of the total probability, so dropping
                        // the state from the forward recursion changes every
                        // later statistic by less than that: the forward pass
                        // then only follows the narrow band where the
                        // posterior lives instead of every reachable state.
                        alpha[off + j] = LZERO;
                        continue;
                    }
                    if w <= 0.0 {
                        continue;
                    }
                    let g = lg.exp() * w;
                    let macc = &mut acc.models[m];
                    // Entry into j at t.
                    if en > LSMALL && tr.entry[j] > LSMALL {
                        let lx = en + tr.entry[j] + bj + bb - log_p;
                        if lx > NEGLIGIBLE {
                            macc.trans[j + 1] += lx.exp() * w;
                        }
                    }
                    // Transitions out of j (HTK numbering j+1).
                    if t + 1 < t_len {
                        for &(jj, la) in tr.succs(j) {
                            let bn = beta[(t + 1) * total + off + jj];
                            if bn > LSMALL {
                                let lx = a + la + self.bt(t + 1, k, jj) + bn - log_p;
                                if lx > NEGLIGIBLE {
                                    macc.trans[(j + 1) * n_all + jj + 1] += lx.exp() * w;
                                }
                            }
                        }
                    }
                    if leave > LSMALL && tr.exit[j] > LSMALL {
                        let lx = a + tr.exit[j] + leave - log_p;
                        if lx > NEGLIGIBLE {
                            macc.trans[(j + 1) * n_all + tr.n + 1] += lx.exp() * w;
                        }
                    }
                    // Occupancy, means and variances.
                    let sacc = &mut macc.states[j];
                    sacc.occ += g;
                    let st = &self.set.models[m].states[j];
                    let ts = self.table.offset(u) + j;
                    let (c0, c1) = self.table.components_of(ts);
                    for (ci, c) in (c0..c1).enumerate() {
                        let gc = if self.mixtures {
                            g * (self.table.log_weight(c) + self.comp_ll[t * n_comp + c] - self.b[t * s_tab + ts]).exp()
                        } else {
                            g
                        };
                        if gc <= 0.0 {
                            continue;
                        }
                        sacc.comp_occ[ci] += gc;
                        let mu = st.components[ci].mean();
                        let (s1, s2) = (&mut sacc.s1[ci], &mut sacc.s2[ci]);
                        // Zipped iterators: no bounds checks, so this vectorises.
                        for (((a1, a2), xv), m) in s1.iter_mut().zip(s2.iter_mut()).zip(x).zip(mu) {
                            let dx = xv - m;
                            *a1 += gc * dx;
                            *a2 += gc * dx * dx;
                        }
                    }
                }
            }
            std::mem::swap(&mut alpha, &mut alpha_prev);
        }
        acc.log_prob += log_p;
        acc.frames += t_len;
        acc.utterances += 1;
        log_p
    }
}

/// The distinct values of a list, sorted.
fn dedup(v: &[usize]) -> Vec<usize> {
    let mut u = v.to_vec();
    u.sort_unstable();
    u.dedup();
    u
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ClassInventory, Gaussian, Hmm, Mixture, Topology, TransMatrix};

    /// A two-model set with distinct 1-D states; `tee` makes model B skippable.
    fn tiny(tee: bool) -> ModelSet {
        let inv = ClassInventory {
            classes: vec![
                crate::model::ClassDef {
                    name: "A".into(),
                    role: crate::model::ClassRole::Grasp,
                    description: String::new(),
                },
                crate::model::ClassDef {
                    name: "B".into(),
                    role: crate::model::ClassRole::Release,
                    description: String::new(),
                },
            ],
        };
        let mut a =
            Hmm::new("A", &Topology::LeftToRight { states: 2, skip: false }, &Gaussian::new(vec![0.0], vec![1.0]));
        a.states[0] = Mixture::single(Gaussian::new(vec![-1.0], vec![0.5]));
        a.states[1] = Mixture {
            weights: vec![0.4, 0.6],
            components: vec![Gaussian::new(vec![0.5], vec![1.0]), Gaussian::new(vec![1.5], vec![0.3])],
        };
        a.trans.set(1, 1, 0.7);
        a.trans.set(1, 2, 0.3);
        let mut bt = TransMatrix::zeros(4);
        bt.set(0, 1, 0.8);
        bt.set(0, 2, if tee { 0.0 } else { 0.2 });
        bt.set(0, 3, if tee { 0.2 } else { 0.0 });
        bt.set(1, 1, 0.5);
        bt.set(1, 2, 0.3);
        bt.set(1, 3, 0.2);
        bt.set(2, 1, 0.1);
        bt.set(2, 2, 0.6);
        bt.set(2, 3, 0.3);
        let mut b = Hmm::new("B", &Topology::Matrix(bt), &Gaussian::new(vec![0.0], vec![1.0]));
        b.states[0] = Mixture::single(Gaussian::new(vec![2.0], vec![0.8]));
        b.states[1] = Mixture::single(Gaussian::new(vec![-0.5], vec![2.0]));
        // An ergodic model, so the dense log-sum-exp path is checked too.
        let mut c = Hmm::new("C", &Topology::Ergodic { states: 3 }, &Gaussian::new(vec![0.0], vec![1.0]));
        for (j, mu) in [-1.5, 0.5, 2.5].iter().enumerate() {
            c.states[j] = Mixture::single(Gaussian::new(vec![*mu], vec![0.7 + 0.2 * j as f64]));
        }
        crate::model::hmm::fixtures::set_unequal_ergodic_3(&mut c);
        let mut inv = inv;
        inv.classes.push(crate::model::ClassDef {
            name: "C".into(),
            role: crate::model::ClassRole::Garbage,
            description: String::new(),
        });
        ModelSet { models: vec![a, b, c], inventory: inv, var_floor: None }
    }

    /// Brute force: enumerate every state path through the chain, HTK style.
    /// A path is a sequence of (position, state) per frame; returns Σ P and the
    /// expected occupancy of every (model, state).
    fn brute(set: &ModelSet, positions: &[usize], obs: &[f64]) -> (f64, Vec<Vec<f64>>) {
        // States of the expanded chain: (position, emitting state 1..=n), plus
        // entry/exit handled by walking through non-emitting states.
        fn walk(
            set: &ModelSet,
            positions: &[usize],
            obs: &[f64],
            t: usize,
            k: usize,
            s: usize, // HTK state in model positions[k]; 0 = entry
            p: f64,
            path: &mut Vec<(usize, usize)>,
            total: &mut f64,
            occ: &mut Vec<Vec<f64>>,
        ) {
            let m = &set.models[positions[k]];
            let n = m.num_emitting();
            for next in 1..=n + 1 {
                let a = m.trans.get(s, next);
                if a <= 0.0 {
                    continue;
                }
                if next == n + 1 {
                    // Exit: go to the next position's entry, or finish.
                    if k + 1 == positions.len() {
                        if t == obs.len() {
                            *total += p * a;
                            for &(mm, ss) in path.iter() {
                                occ[mm][ss] += p * a;
                            }
                        }
                    } else {
                        walk(set, positions, obs, t, k + 1, 0, p * a, path, total, occ);
                    }
                } else if t < obs.len() {
                    let b = m.states[next - 1].log_pdf(&[obs[t]]).exp();
                    path.push((positions[k], next - 1));
                    walk(set, positions, obs, t + 1, k, next, p * a * b, path, total, occ);
                    path.pop();
                }
            }
        }
        let mut total = 0.0;
        let mut occ: Vec<Vec<f64>> = set.models.iter().map(|m| vec![0.0; m.num_emitting()]).collect();
        walk(set, positions, obs, 0, 0, 0, 1.0, &mut Vec::new(), &mut total, &mut occ);
        for row in &mut occ {
            for v in row.iter_mut() {
                *v /= total;
            }
        }
        (total, occ)
    }

    #[test]
    fn forward_backward_matches_brute_force() {
        for tee in [false, true] {
            let set = tiny(tee);
            let obs_v = [-0.9, -1.2, 0.4, 1.6, 2.2, -0.4, 0.1];
            for positions in [vec![0, 1], vec![0, 1, 0], vec![1, 0, 1], vec![2, 0, 2], vec![0, 2, 1]] {
                let obs = ObsMatrix::from_flat(1, obs_v.to_vec()).unwrap();
                let mut acc = Accumulators::new(&set);
                let lp = accumulate(&set, &positions, &obs, &mut acc, None).unwrap();
                let (p, occ) = brute(&set, &positions, &obs_v);
                assert!((lp - p.ln()).abs() < 1e-9, "tee {tee} {positions:?}: {lp} vs {}", p.ln());
                for (m, row) in occ.iter().enumerate() {
                    for (j, o) in row.iter().enumerate() {
                        let got = acc.models[m].states[j].occ;
                        assert!((got - o).abs() < 1e-9, "tee {tee} {positions:?} occ m{m} s{j}: {got} vs {o}");
                    }
                }
                // Occupancies sum to the number of frames.
                let sum: f64 = acc.models.iter().flat_map(|m| m.states.iter().map(|s| s.occ)).sum();
                assert!((sum - obs_v.len() as f64).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_wide_beam_changes_nothing_and_a_narrow_one_still_finds_a_path() {
        let set = tiny(false);
        let obs = ObsMatrix::from_flat(1, vec![-0.9, -1.2, 0.4, 1.6, 2.2, -0.4, 0.1, 1.0, 1.4, 2.0]).unwrap();
        let mut exact = Accumulators::new(&set);
        let lp = accumulate(&set, &[0, 1, 0], &obs, &mut exact, None).unwrap();
        let mut wide = Accumulators::new(&set);
        let lw = accumulate(&set, &[0, 1, 0], &obs, &mut wide, Some(1000.0)).unwrap();
        assert_eq!(lp, lw);
        assert_eq!(exact, wide);
        // A beam of almost nothing prunes nearly every state; the retry with a
        // doubled beam (or none) must still give a path.
        let mut narrow = Accumulators::new(&set);
        let ln = accumulate(&set, &[0, 1, 0], &obs, &mut narrow, Some(1e-3)).unwrap();
        assert!(ln <= lp + 1e-9 && ln > LSMALL);
    }

    #[test]
    fn too_short_is_reported() {
        let set = tiny(false);
        let obs = ObsMatrix::from_flat(1, vec![0.0; 2]).unwrap();
        let mut acc = Accumulators::new(&set);
        assert_eq!(accumulate(&set, &[0, 1], &obs, &mut acc, None), Err(FbFailure::TooShort { frames: 2, needed: 3 }));
    }
}
