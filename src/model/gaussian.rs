//! Diagonal-covariance Gaussian densities and their mixtures, in the log domain.

use serde::{Deserialize, Serialize};

/// `ln(2π)`.
const LN_2PI: f64 = 1.837_877_066_409_345_3;

/// The log of zero, kept finite so that no infinity ever leaves the engine.
/// HTK uses -1e10 for the same purpose (LZERO).
pub const LZERO: f64 = -1.0e10;

/// Values below this are treated as log zero.
pub const LSMALL: f64 = -0.5e10;

/// Steps per unit of the [`log_add_fast`] table.
const SOFTPLUS_STEPS: f64 = 64.0;
/// The table reaches this far below zero; beyond it `ln(1 + e^d)` is under
/// f64's epsilon relative to any score and the sum is the larger term.
const SOFTPLUS_REACH: f64 = 36.7;

/// `ln(1 + e^d)` and the logistic `e^d / (1 + e^d)` at `d = -i / 64`, for
/// [`log_add_fast`]'s Taylor steps.
static SOFTPLUS: std::sync::LazyLock<Vec<(f64, f64)>> = std::sync::LazyLock::new(|| {
    let n = (SOFTPLUS_REACH * SOFTPLUS_STEPS).ceil() as usize + 2;
    (0..n)
        .map(|i| {
            let d = -(i as f64) / SOFTPLUS_STEPS;
            let e = d.exp();
            ((1.0 + e).ln(), e / (1.0 + e))
        })
        .collect()
});

/// [`log_add`] without calling `exp` and `ln`: `ln(1 + e^d)` comes from a
/// table at steps of 1/64 and a fourth-order Taylor step from the nearest
/// entry (the derivatives of `ln(1 + e^d)` are polynomials in the logistic
/// function, so one stored logistic value gives all of them). The absolute
/// error is below 1e-13 (the step is at most 1/128, the fifth derivative is
/// below 1/8: (1/128)^5 / 120 / 8 = 3e-14), far under the ulp of a
/// log-likelihood of a whole recording, so the sums of forward-backward are
/// those of [`log_add`] to every digit that matters; it is several times
/// faster, and forward-backward spends most of its time in log-additions.
#[inline]
pub fn log_add_fast(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a > b { (a, b) } else { (b, a) };
    if lo < LSMALL {
        return hi;
    }
    let d = lo - hi;
    if d < -SOFTPLUS_REACH {
        return hi;
    }
    let i = (-d * SOFTPLUS_STEPS + 0.5) as usize;
    let r = d + i as f64 / SOFTPLUS_STEPS;
    let (f, s) = SOFTPLUS[i];
    let s2 = s * (1.0 - s);
    let s3 = s2 * (1.0 - 2.0 * s);
    let s4 = s2 * (1.0 - 6.0 * s + 6.0 * s * s);
    hi + f + r * (s + r * (0.5 * s2 + r * (s3 * (1.0 / 6.0) + r * (s4 * (1.0 / 24.0)))))
}

/// `ln(exp(a) + exp(b))` without overflow or underflow, log zero aware.
#[inline]
pub fn log_add(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a > b { (a, b) } else { (b, a) };
    if lo < LSMALL {
        return hi;
    }
    let d = lo - hi;
    // exp(-36.7) is below f64 epsilon relative to 1: the sum equals hi.
    if d < -36.7 {
        hi
    } else {
        // ln(1 + y) rather than ln_1p(y): the absolute error is under half an
        // ulp of 1, far below the ulp of `hi` for any realistic score, and
        // `ln` is several times faster than `ln_1p` in the hot loops.
        hi + (1.0 + d.exp()).ln()
    }
}

/// A Gaussian with a diagonal covariance matrix.
///
/// `gconst` is HTK's normalising constant `n ln(2π) + Σ ln σ²`, so that
/// `ln N(x) = -0.5 (gconst + Σ (x-μ)²/σ²)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "GaussianRepr", from = "GaussianRepr")]
pub struct Gaussian {
    mean: Vec<f64>,
    var: Vec<f64>,
    inv_var: Vec<f64>,
    gconst: f64,
}

/// What is stored of a Gaussian: the cached constants are recomputed on load.
#[derive(Serialize, Deserialize)]
struct GaussianRepr {
    mean: Vec<f64>,
    var: Vec<f64>,
}

impl From<GaussianRepr> for Gaussian {
    fn from(r: GaussianRepr) -> Self {
        Gaussian::new(r.mean, r.var)
    }
}

impl From<Gaussian> for GaussianRepr {
    fn from(g: Gaussian) -> Self {
        GaussianRepr { mean: g.mean, var: g.var }
    }
}

/// The smallest variance a Gaussian keeps, so that its density stays finite.
pub const MIN_VAR: f64 = 1e-12;

impl Gaussian {
    /// A Gaussian with the given mean and variances. Variances that are not
    /// finite and at least [`MIN_VAR`] are set to [`MIN_VAR`].
    pub fn new(mean: Vec<f64>, var: Vec<f64>) -> Self {
        debug_assert_eq!(mean.len(), var.len());
        let mut g = Self { mean, var, inv_var: Vec::new(), gconst: 0.0 };
        g.refresh();
        g
    }

    /// Recomputes the cached inverse variances and `gconst`.
    fn refresh(&mut self) {
        for v in &mut self.var {
            if !(v.is_finite() && *v >= MIN_VAR) {
                *v = MIN_VAR;
            }
        }
        self.inv_var = self.var.iter().map(|v| 1.0 / v).collect();
        self.gconst = self.mean.len() as f64 * LN_2PI + self.var.iter().map(|v| v.ln()).sum::<f64>();
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// The mean vector.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The variance vector.
    pub fn var(&self) -> &[f64] {
        &self.var
    }

    /// The inverse variances.
    pub fn inv_var(&self) -> &[f64] {
        &self.inv_var
    }

    /// HTK's `gconst`.
    pub fn gconst(&self) -> f64 {
        self.gconst
    }

    /// Replaces the mean.
    pub fn set_mean(&mut self, mean: Vec<f64>) {
        self.mean = mean;
    }

    /// Replaces the variances and refreshes the cached constants.
    pub fn set_var(&mut self, var: Vec<f64>) {
        self.var = var;
        self.refresh();
    }

    /// Applies a variance floor per dimension; returns how many were floored.
    pub fn floor_var(&mut self, floor: &[f64]) -> usize {
        let mut n = 0;
        for (v, f) in self.var.iter_mut().zip(floor) {
            if *v < *f {
                *v = *f;
                n += 1;
            }
        }
        if n > 0 {
            self.refresh();
        }
        n
    }

    /// The marginal density over the dimensions `keep` (in that order): with a
    /// diagonal covariance, the same Gaussian with the other dimensions left
    /// out. Indices past the dimension are ignored.
    pub fn marginal(&self, keep: &[usize]) -> Gaussian {
        let pick = |v: &[f64]| keep.iter().filter_map(|&k| v.get(k).copied()).collect::<Vec<f64>>();
        Gaussian::new(pick(&self.mean), pick(&self.var))
    }

    /// `ln N(x; μ, σ²)`.
    #[inline]
    pub fn log_pdf(&self, x: &[f64]) -> f64 {
        let mut acc = 0.0;
        for ((xi, m), iv) in x.iter().zip(&self.mean).zip(&self.inv_var) {
            let d = xi - m;
            acc += d * d * iv;
        }
        (-0.5 * (self.gconst + acc)).max(LZERO)
    }
}

/// A weighted sum of diagonal Gaussians: one HMM state's output density.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mixture {
    /// Component weights (linear, summing to one).
    pub weights: Vec<f64>,
    /// The components.
    pub components: Vec<Gaussian>,
}

impl Mixture {
    /// A single-component mixture.
    pub fn single(g: Gaussian) -> Self {
        Self { weights: vec![1.0], components: vec![g] }
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        self.components.first().map_or(0, Gaussian::dim)
    }

    /// The number of components.
    pub fn len(&self) -> usize {
        self.components.len()
    }

    /// True when there is no component.
    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// The marginal mixture over the dimensions `keep` ([`Gaussian::marginal`]
    /// of every component, weights unchanged).
    pub fn marginal(&self, keep: &[usize]) -> Mixture {
        Mixture {
            weights: self.weights.clone(),
            components: self.components.iter().map(|g| g.marginal(keep)).collect(),
        }
    }

    /// `ln b(x) = ln Σ_m w_m N_m(x)`.
    pub fn log_pdf(&self, x: &[f64]) -> f64 {
        let mut acc = LZERO;
        for (w, g) in self.weights.iter().zip(&self.components) {
            if *w > 0.0 {
                acc = log_add(acc, w.ln() + g.log_pdf(x));
            }
        }
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_pdf_matches_closed_form() {
        let g = Gaussian::new(vec![1.0, -2.0], vec![4.0, 0.25]);
        let x = [2.0, -1.5];
        let expect = -0.5 * (2.0 * LN_2PI + (4.0f64).ln() + (0.25f64).ln() + 0.25 + 1.0);
        assert!((g.log_pdf(&x) - expect).abs() < 1e-12);
    }

    /// Leaving dimensions out of a diagonal Gaussian integrates them out: the
    /// marginal's density is the full one's over the kept dimensions.
    #[test]
    fn a_marginal_is_the_density_of_the_kept_dimensions() {
        let g = Gaussian::new(vec![1.0, -2.0, 0.5], vec![4.0, 0.25, 2.0]);
        let m = g.marginal(&[0, 2]);
        assert_eq!(m.mean(), [1.0, 0.5]);
        assert_eq!(m.var(), [4.0, 2.0]);
        let x = [2.0, 9.0, -0.5];
        let expect = -0.5 * (2.0 * LN_2PI + (4.0f64).ln() + (2.0f64).ln() + 0.25 + 0.5);
        assert!((m.log_pdf(&[x[0], x[2]]) - expect).abs() < 1e-12);
        let mix = Mixture { weights: vec![0.25, 0.75], components: vec![g.clone(), g.marginal(&[0, 1, 2])] };
        let mm = mix.marginal(&[1]);
        assert_eq!(mm.weights, [0.25, 0.75]);
        let one = Gaussian::new(vec![-2.0], vec![0.25]);
        assert!((mm.log_pdf(&[-1.0]) - one.log_pdf(&[-1.0])).abs() < 1e-12);
    }

    #[test]
    fn log_add_is_stable() {
        assert!((log_add(0.0, 0.0) - 2f64.ln()).abs() < 1e-15);
        assert_eq!(log_add(LZERO, -3.0), -3.0);
        assert_eq!(log_add(-1000.0, 0.0), 0.0);
        assert!((log_add(-1.0, -2.0) - ((-1f64).exp() + (-2f64).exp()).ln()).abs() < 1e-14);
    }

    #[test]
    fn log_add_fast_equals_log_add() {
        // Every difference from 0 to beyond the table's reach, finely, and
        // around large scores where the ulp is coarse.
        let mut worst: f64 = 0.0;
        for k in 0..400_000 {
            let d = -(k as f64) * 1e-4;
            for hi in [0.0, -3.5, 1234.5, -2.3e6] {
                let (a, b) = (hi, hi + d);
                let exact = hi + (1.0 + d.exp()).ln();
                worst = worst.max((log_add_fast(a, b) - exact).abs() - f64::EPSILON * hi.abs());
                assert_eq!(log_add_fast(a, b), log_add_fast(b, a));
            }
        }
        assert!(worst < 1e-13, "largest error {worst:e}");
        assert_eq!(log_add_fast(LZERO, -3.0), -3.0);
        assert_eq!(log_add_fast(-3.0, LZERO), -3.0);
        assert_eq!(log_add_fast(-1000.0, 0.0), 0.0);
    }

    #[test]
    fn mixture_of_two_equal_components_is_the_component() {
        let g = Gaussian::new(vec![0.0], vec![1.0]);
        let m = Mixture { weights: vec![0.5, 0.5], components: vec![g.clone(), g.clone()] };
        assert!((m.log_pdf(&[0.3]) - g.log_pdf(&[0.3])).abs() < 1e-12);
    }

    #[test]
    fn deserialised_gaussian_recomputes_constants() {
        let g = Gaussian::new(vec![0.0, 1.0], vec![2.0, 3.0]);
        let s = serde_json::to_string(&g).unwrap();
        let back: Gaussian = serde_json::from_str(&s).unwrap();
        assert_eq!(back, g);
    }
}
