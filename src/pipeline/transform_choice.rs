//! A feature transform chosen for a training run (`grasplab train --transform
//! pca|lda`): fitted on the training demonstrations, stored with the model
//! set, applied to every frame before the models see it (HTK's input
//! transform, an `<INPUTXFORM>` applied by HParm).
//!
//! Diagonal-covariance Gaussians cannot separate classes that differ along
//! a diagonal direction of correlated sensors (two bend sensors over one
//! finger, a pad and its neighbour). LDA rotates the features so the
//! within-class covariance is the identity, largest between-class spread
//! first; PCA decorrelates without labels. LDA needs time-aligned labels: the
//! same segments the bootstrap starts from (reference labels, or segments
//! made from the contacts).

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

use crate::data::Demonstration;
use crate::data::Session;
use crate::model::transform::{FeatureTransform, TransformKind};
use crate::model::{ObsMatrix, Segment};

use super::TrainSpec;

/// The within-class covariance is regularised by this fraction of its mean
/// variance (dead or collinear features).
const REGULARISATION: f64 = 0.01;

/// What was asked for and, once trained, the fitted matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransformChoice {
    /// PCA or LDA.
    pub kind: TransformKind,
    /// Output dimensions; `None` keeps as many as the features have.
    pub dims: Option<usize>,
    /// The fitted transform; `None` until training fits it.
    #[serde(default)]
    pub fitted: Option<FeatureTransform>,
    /// How many demonstrations (and frames) it was fitted on.
    #[serde(default)]
    pub fitted_on: (usize, usize),
}

impl TransformChoice {
    /// A transform of `kind` keeping `dims` dimensions (all when `None`).
    pub fn new(kind: TransformKind, dims: Option<usize>) -> Self {
        Self { kind, dims, fitted: None, fitted_on: (0, 0) }
    }

    /// Fits it on `train` under `spec` (whose own transform is not applied).
    /// LDA is refused without time-aligned labels, saying what to do.
    pub fn fit(&self, session: &Session, train: &[&Demonstration], spec: &TrainSpec) -> Result<Self> {
        let plain = TrainSpec { transform: None, ..spec.clone() };
        let obs: Vec<ObsMatrix> =
            train.iter().map(|d| super::features_of(session, d, &plain)).collect::<Result<_>>()?;
        let dim = obs.first().map_or(0, ObsMatrix::dim);
        let k = self.dims.unwrap_or(dim).min(dim);
        if k == 0 {
            bail!("--transform-dims must be at least 1 (the features have {dim} dimensions)");
        }
        let frames: usize = obs.iter().map(ObsMatrix::len).sum();
        let fitted = match self.kind {
            TransformKind::Pca => {
                let refs: Vec<&ObsMatrix> = obs.iter().collect();
                FeatureTransform::fit_pca(&refs, k)?
            }
            TransformKind::Lda => {
                let start = super::recipe::resolve_start(session, train, &plain);
                let labelled: Vec<(&ObsMatrix, &[Segment])> =
                    train.iter().enumerate().filter_map(|(i, d)| start.segments(i, d).map(|s| (&obs[i], s))).collect();
                if labelled.len() < 2 {
                    bail!(
                        "--transform lda needs time-aligned labels on at least two training demonstrations \
                         (reference labels, or contacts to make them from); {} of {} have them: use --transform pca, \
                         or label some demonstrations first",
                        labelled.len(),
                        train.len()
                    );
                }
                FeatureTransform::fit_lda(&labelled, k, REGULARISATION)?
            }
        };
        Ok(Self { fitted: Some(fitted), fitted_on: (train.len(), frames), ..self.clone() })
    }

    /// One line for a training report.
    pub fn note(&self) -> String {
        let what = match self.kind {
            TransformKind::Pca => "PCA",
            TransformKind::Lda => "LDA (within-class covariance made the identity)",
        };
        match &self.fitted {
            Some(t) => format!(
                "features transformed by {what}: {} -> {} dimensions, fitted on {} training demonstrations ({} frames)",
                t.input_dim(),
                t.output_dim(),
                self.fitted_on.0,
                self.fitted_on.1
            ),
            None => format!("features to be transformed by {what} (not fitted)"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::FeatureSet;
    use crate::model::train::Control;
    use crate::sim::{simulate_session, CorpusConfig};

    #[test]
    fn lda_is_fitted_at_training_stored_and_applied_to_recognition() {
        let s = simulate_session(&CorpusConfig { demos_per_user: 4, train_per_user: 3, ..CorpusConfig::small(2) }, "t")
            .expect("simulates");
        let train: Vec<&Demonstration> = s.split.train.iter().filter_map(|id| s.demonstration(id)).collect();
        let test: Vec<&Demonstration> = s.split.test.iter().filter_map(|id| s.demonstration(id)).collect();
        let mut spec = TrainSpec::with_features(FeatureSet::AngTac);
        spec.init = super::super::InitMode::Bootstrap;
        spec.iterations = 2;
        spec.tune_penalty = false;
        spec.transform = Some(TransformChoice::new(TransformKind::Lda, Some(6)));
        let (tm, _) = super::super::train(&s, &train, &spec, "lda", &Control::default()).expect("trains");
        let t = tm.spec.transform.as_ref().and_then(|t| t.fitted.as_ref()).expect("fitted");
        assert_eq!(t.output_dim(), 6);
        assert_eq!(tm.models.models[0].states[0].dim(), 6);
        assert!(
            tm.report.notes.iter().any(|n| n.contains("LDA") && n.contains("-> 6 dimensions")),
            "{:?}",
            tm.report.notes
        );
        let hyps = super::super::recognize(&s, &tm, &test).expect("recognises");
        assert_eq!(hyps.len(), test.len());
        // Without labels LDA is refused and says what to do.
        let mut flat = spec.clone();
        flat.init = super::super::InitMode::Flat;
        let e = TransformChoice::new(TransformKind::Lda, None).fit(&s, &train, &flat).expect_err("no labels");
        assert!(format!("{e:#}").contains("--transform pca"), "{e:#}");
    }
}
