//! Perception implementations that read the twin's ground truth: the oracle, and the noisy oracle
//! with seeded, configurable degradations.

use flowbot_controller::articulation::ArticulationType;
use flowbot_controller::perception::{Perception, PerceptionError, PerceptionInput, Prediction};
use flowbot_objects::JointType;
use nalgebra::{Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::observation::Observation;

/// Degradations of the noisy oracle (all off by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct OracleNoise {
    /// Standard deviation of a random rotation applied to each f and r [rad].
    pub angular_sigma_rad: f64,
    /// Standard deviation of a multiplicative magnitude error (1 + N(0, σ)).
    pub magnitude_sigma: f64,
    /// Fraction of masked points whose prediction is dropped (zero).
    pub drop_fraction: f64,
    /// Fraction of masked points given another point's prediction from off the part.
    pub wrong_part_fraction: f64,
    /// Seed.
    pub seed: u64,
    /// Return NaN outputs (fault injection).
    pub inject_nan: bool,
}

/// Flow, projection and type of the latest observation.
type GroundTruth = (Vec<[f64; 3]>, Vec<[f64; 3]>, ArticulationType);

/// Ground-truth perception, optionally degraded.
#[derive(Debug, Clone)]
pub struct OraclePerception {
    noise: OracleNoise,
    rng: ChaCha8Rng,
    truth: Option<GroundTruth>,
    name: String,
}

impl OraclePerception {
    /// An oracle with `noise` (all zero: exact ground truth).
    pub fn new(noise: OracleNoise) -> Self {
        let exact = noise
            == OracleNoise {
                seed: noise.seed,
                ..Default::default()
            };
        OraclePerception {
            rng: ChaCha8Rng::seed_from_u64(noise.seed),
            noise,
            truth: None,
            name: if exact {
                "oracle".into()
            } else {
                "noisy_oracle".into()
            },
        }
    }

    /// Hand the oracle the ground truth of the observation it is about to be asked about.
    pub fn set_observation(&mut self, obs: &Observation) {
        let kind = match obs.axis.joint_type {
            JointType::Revolute => ArticulationType::Revolute,
            JointType::Prismatic => ArticulationType::Prismatic,
        };
        self.truth = Some((obs.labels.flow.clone(), obs.labels.projection.clone(), kind));
    }

    fn perturb(&mut self, v: [f64; 3]) -> [f64; 3] {
        let mut x = Vector3::from(v);
        if self.noise.angular_sigma_rad > 0.0 {
            let axis = loop {
                let a = Vector3::new(
                    self.rng.random_range(-1.0..1.0),
                    self.rng.random_range(-1.0..1.0),
                    self.rng.random_range(-1.0..1.0),
                );
                if a.norm() > 0.1 && a.norm() <= 1.0 {
                    break a.normalize();
                }
            };
            let n = Normal::new(0.0, self.noise.angular_sigma_rad).expect("sigma ≥ 0");
            x = Rotation3::from_scaled_axis(axis * n.sample(&mut self.rng)) * x;
        }
        if self.noise.magnitude_sigma > 0.0 {
            let n = Normal::new(1.0, self.noise.magnitude_sigma).expect("sigma ≥ 0");
            x *= n.sample(&mut self.rng).max(0.0);
        }
        [x.x, x.y, x.z]
    }
}

impl Perception for OraclePerception {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        let Some((flow, proj, kind)) = self.truth.take() else {
            return Err(PerceptionError::NoObservation);
        };
        if flow.len() != input.points.len() {
            return Err(PerceptionError::Failed(format!(
                "oracle labels cover {} points, the input has {}",
                flow.len(),
                input.points.len()
            )));
        }
        let mut out = Prediction {
            flow,
            projection: proj,
            kind: Some(kind),
        };
        let n = out.flow.len();
        let off: Vec<usize> = (0..n).filter(|&i| !input.mask[i]).collect();
        for i in 0..n {
            if !input.mask[i] {
                continue;
            }
            if self.noise.drop_fraction > 0.0 && self.rng.random::<f64>() < self.noise.drop_fraction
            {
                out.flow[i] = [0.0; 3];
                out.projection[i] = [0.0; 3];
                continue;
            }
            if self.noise.wrong_part_fraction > 0.0
                && !off.is_empty()
                && self.rng.random::<f64>() < self.noise.wrong_part_fraction
            {
                // A prediction that belongs to some other point: random direction, plausible size.
                let j = off[self.rng.random_range(0..off.len())];
                let d = Vector3::from(input.points[j]) - Vector3::from(input.points[i]);
                let f = Vector3::new(
                    self.rng.random_range(-1.0..1.0),
                    self.rng.random_range(-1.0..1.0),
                    self.rng.random_range(-1.0..1.0),
                );
                out.flow[i] = [f.x, f.y, f.z];
                out.projection[i] = [d.x, d.y, d.z];
                continue;
            }
            out.flow[i] = self.perturb(out.flow[i]);
            out.projection[i] = self.perturb(out.projection[i]);
        }
        if self.noise.inject_nan
            && let Some(i) = input.mask.iter().position(|m| *m)
        {
            out.flow[i][0] = f64::NAN;
        }
        Ok(out)
    }

    fn name(&self) -> &str {
        &self.name
    }
}
