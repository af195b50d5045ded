//! Prediction averaged over several trained networks (a model ensemble): networks trained
//! apart make different errors on categories none of them has seen, and the mean of their flow,
//! projection and type logits is the ensemble's prediction. Each member costs one more forward
//! pass per observation.

use crate::inference::CloudPrediction;

/// Most networks in one ensemble, the first included.
pub const MAX_MEMBERS: usize = 8;

/// Why a network is refused as an ensemble member.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnsembleError {
    /// The member takes clouds of another size than the first network.
    #[error(
        "ensemble member {index}: its network takes {got} points per cloud, the first one {expected}"
    )]
    NumPoints {
        /// Position of the member (the first network is 0).
        index: usize,
        /// Points per cloud of the first network.
        expected: usize,
        /// Points per cloud of the member.
        got: usize,
    },
    /// More networks than [`MAX_MEMBERS`].
    #[error("ensemble: {0} networks, at most {MAX_MEMBERS} allowed")]
    TooMany(usize),
}

/// The per-point mean of flow and projection and the mean of the type logits over `preds`,
/// predictions of one cloud by different networks (points in the same order). Each value is
/// summed first and divided once, so identical members give exactly their own prediction.
/// `None` for no prediction or predictions of different lengths.
pub fn mean_prediction(preds: &[CloudPrediction]) -> Option<CloudPrediction> {
    let first = preds.first()?;
    let n = first.flow.len();
    if preds
        .iter()
        .any(|p| p.flow.len() != n || p.projection.len() != n)
    {
        return None;
    }
    let k = preds.len() as f32;
    let mut mean = CloudPrediction {
        flow: vec![[0.0; 3]; n],
        projection: vec![[0.0; 3]; n],
        logits: [0.0; 2],
    };
    for p in preds {
        for i in 0..n {
            for j in 0..3 {
                mean.flow[i][j] += p.flow[i][j];
                mean.projection[i][j] += p.projection[i][j];
            }
        }
        mean.logits[0] += p.logits[0];
        mean.logits[1] += p.logits[1];
    }
    for i in 0..n {
        for j in 0..3 {
            mean.flow[i][j] /= k;
            mean.projection[i][j] /= k;
        }
    }
    mean.logits = mean.logits.map(|l| l / k);
    Some(mean)
}
