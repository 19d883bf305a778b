//! Observation matrices: one feature vector per frame, stored contiguously.

use serde::{Deserialize, Serialize};

/// A sequence of feature vectors of equal dimension, frame-major and contiguous
/// (frame `t` is `data[t * dim .. (t + 1) * dim]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ObsMatrix {
    dim: usize,
    data: Vec<f64>,
}

impl ObsMatrix {
    /// An empty matrix of the given dimension.
    pub fn new(dim: usize) -> Self {
        Self { dim, data: Vec::new() }
    }

    /// A matrix from contiguous frame-major data. `None` when the length is not
    /// a multiple of `dim` or `dim` is zero.
    pub fn from_flat(dim: usize, data: Vec<f64>) -> Option<Self> {
        if dim == 0 || data.len() % dim != 0 {
            return None;
        }
        Some(Self { dim, data })
    }

    /// A matrix from rows. `None` when the rows differ in length or there are none
    /// with a non-zero length.
    pub fn from_rows(rows: &[Vec<f64>]) -> Option<Self> {
        let dim = rows.first()?.len();
        if dim == 0 || rows.iter().any(|r| r.len() != dim) {
            return None;
        }
        Some(Self { dim, data: rows.iter().flatten().copied().collect() })
    }

    /// Appends one frame. Panics never: a frame of the wrong length is refused.
    pub fn push(&mut self, frame: &[f64]) -> bool {
        if frame.len() != self.dim {
            return false;
        }
        self.data.extend_from_slice(frame);
        true
    }

    /// The feature dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The number of frames.
    pub fn len(&self) -> usize {
        if self.dim == 0 {
            0
        } else {
            self.data.len() / self.dim
        }
    }

    /// True when there are no frames.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Frame `t`.
    pub fn frame(&self, t: usize) -> &[f64] {
        &self.data[t * self.dim..(t + 1) * self.dim]
    }

    /// Frame `t`, to change in place (a feature normalisation).
    pub fn frame_mut(&mut self, t: usize) -> &mut [f64] {
        &mut self.data[t * self.dim..(t + 1) * self.dim]
    }

    /// Iterates over frames.
    pub fn frames(&self) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(self.dim.max(1))
    }

    /// The frames `start..=end` as a new matrix.
    pub fn slice(&self, start: usize, end: usize) -> ObsMatrix {
        Self { dim: self.dim, data: self.data[start * self.dim..(end + 1) * self.dim].to_vec() }
    }

    /// Every frame with only the dimensions `keep` (in that order); indices
    /// past the dimension are ignored. The observations of
    /// [`super::ModelSet::marginal`].
    pub fn select_dims(&self, keep: &[usize]) -> ObsMatrix {
        let keep: Vec<usize> = keep.iter().copied().filter(|&k| k < self.dim).collect();
        let data = self.frames().flat_map(|f| keep.iter().map(move |&k| f[k])).collect();
        Self { dim: keep.len(), data }
    }

    /// The contiguous data.
    pub fn as_flat(&self) -> &[f64] {
        &self.data
    }

    /// The position (frame, dimension) of the first NaN or infinite value.
    pub fn first_non_finite(&self) -> Option<(usize, usize)> {
        self.data.iter().position(|v| !v.is_finite()).map(|i| (i / self.dim, i % self.dim))
    }
}
