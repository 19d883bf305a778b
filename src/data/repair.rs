//! Repairing non-finite samples, on request only.
//!
//! By default every reader and the feature pipeline refuse a NaN or infinite
//! sample with its place (file, line or frame, channel). A recording with a
//! few dropped samples is still worth keeping, so importers offer an explicit
//! option that calls [`interpolate_non_finite`]: each run of non-finite values
//! in a channel is replaced by the straight line between the finite values on
//! either side (or by the nearest finite value at the start or end of the
//! recording), and the runs are returned so that the caller can warn with
//! their places.

use super::demonstration::RawFrames;

/// One run of non-finite values in one channel that was replaced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RepairedRun {
    /// The channel index.
    pub channel: usize,
    /// The first frame of the run.
    pub first: usize,
    /// The last frame of the run (inclusive).
    pub last: usize,
}

impl RepairedRun {
    /// How many values the run replaced.
    pub fn len(&self) -> usize {
        self.last - self.first + 1
    }

    /// Always false: a run holds at least one value.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// Why the samples could not be repaired.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RepairError {
    /// A channel has no finite value at all: there is nothing to interpolate from.
    #[error("channel #{channel} has no finite value to interpolate from")]
    NoFiniteValue {
        /// The channel index.
        channel: usize,
    },
}

/// Replaces every NaN or infinite value of `raw` by linear interpolation
/// between the nearest finite values of its channel, in frame order (frames,
/// not timestamps: the same convention as the feature pipeline's deltas).
/// Returns the runs replaced, by channel then frame; an empty list when every
/// value was finite. Nothing is changed when an error is returned.
pub fn interpolate_non_finite(raw: &mut RawFrames) -> Result<Vec<RepairedRun>, RepairError> {
    let nc = raw.channels;
    let frames = raw.len();
    if nc == 0 || frames == 0 || raw.data.iter().all(|v| v.is_finite()) {
        return Ok(Vec::new());
    }
    // Check first so that an error leaves the frames as they were.
    for c in 0..nc {
        if (0..frames).all(|t| !raw.data[t * nc + c].is_finite()) {
            return Err(RepairError::NoFiniteValue { channel: c });
        }
    }
    let mut runs = Vec::new();
    for c in 0..nc {
        let at = |t: usize| t * nc + c;
        let mut t = 0;
        while t < frames {
            if raw.data[at(t)].is_finite() {
                t += 1;
                continue;
            }
            let first = t;
            while t < frames && !raw.data[at(t)].is_finite() {
                t += 1;
            }
            let last = t - 1;
            let before = first.checked_sub(1).map(|b| raw.data[at(b)]);
            let after = (t < frames).then(|| raw.data[at(t)]);
            for k in first..=last {
                raw.data[at(k)] = match (before, after) {
                    (Some(a), Some(b)) => {
                        // first - 1 and last + 1 are the finite ends.
                        let span = (last + 2 - first) as f64;
                        let w = (k + 1 - first) as f64 / span;
                        a + (b - a) * w
                    }
                    (Some(a), None) => a,
                    (None, Some(b)) => b,
                    // Excluded by the check above.
                    (None, None) => 0.0,
                };
            }
            runs.push(RepairedRun { channel: c, first, last });
        }
    }
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_interpolated_linearly_and_edges_copy_the_nearest_value() {
        let nan = f64::NAN;
        // Two channels, five frames; channel 0 has an inner run, channel 1 runs at both ends.
        let mut raw =
            RawFrames::new(2, vec![0.0, nan, nan, f64::INFINITY, f64::NEG_INFINITY, 5.0, nan, 6.0, 8.0, nan]).unwrap();
        let runs = interpolate_non_finite(&mut raw).unwrap();
        assert_eq!(
            runs,
            vec![
                RepairedRun { channel: 0, first: 1, last: 3 },
                RepairedRun { channel: 1, first: 0, last: 1 },
                RepairedRun { channel: 1, first: 4, last: 4 },
            ]
        );
        assert_eq!(raw.data, vec![0.0, 5.0, 2.0, 5.0, 4.0, 5.0, 6.0, 6.0, 8.0, 6.0]);
        assert_eq!(runs.iter().map(RepairedRun::len).sum::<usize>(), 6);
    }

    #[test]
    fn a_channel_without_finite_values_is_refused_and_nothing_changes() {
        let mut raw = RawFrames::new(2, vec![1.0, f64::NAN, f64::NAN, f64::NAN]).unwrap();
        let before = format!("{:?}", raw.data);
        assert_eq!(interpolate_non_finite(&mut raw), Err(RepairError::NoFiniteValue { channel: 1 }));
        assert_eq!(format!("{:?}", raw.data), before);
    }

    #[test]
    fn finite_frames_are_left_alone() {
        let mut raw = RawFrames::new(1, vec![1.0, 2.0]).unwrap();
        assert!(interpolate_non_finite(&mut raw).unwrap().is_empty());
        assert_eq!(raw.data, vec![1.0, 2.0]);
    }
}
