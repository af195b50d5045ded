//! Network configuration: cloud size, set-abstraction levels, feature-propagation and head widths.

use serde::{Deserialize, Serialize};

/// One set-abstraction level: farthest-point-sampled centroids, a ball query around each, and a
/// shared per-neighbour MLP followed by a max over the neighbours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetAbstractionConfig {
    /// Centroids as a fraction of the previous level's points.
    pub ratio: f32,
    /// Ball-query radius [m].
    pub radius_m: f32,
    /// Neighbours per centroid (the ball is padded by repeating the first neighbour found).
    pub neighbours: usize,
    /// MLP widths; the last one is the level's feature width.
    pub widths: Vec<usize>,
}

/// The point each cloud is centred on before the network sees it. Flow and projection are
/// vectors, so the labels do not depend on it; the network's absolute coordinates (the global
/// set abstraction and the input skip) do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputCentre {
    /// Mean of the cloud's valid points (the shipped weights; weights files written before this
    /// field existed).
    #[default]
    Cloud,
    /// Mean of the part's valid points (mask on), or of the cloud's when none is masked.
    Part,
}

/// The whole FlowProjNet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    /// Points per cloud the network sees.
    pub num_points: usize,
    /// What each cloud is centred on.
    #[serde(default)]
    pub centre: InputCentre,
    /// Set-abstraction level 1 (from the input points).
    pub sa1: SetAbstractionConfig,
    /// Set-abstraction level 2 (from the level-1 centroids).
    pub sa2: SetAbstractionConfig,
    /// MLP widths of the global set abstraction over all level-2 centroids.
    pub global_widths: Vec<usize>,
    /// Feature propagation global → level 2 (MLP widths).
    pub fp3_widths: Vec<usize>,
    /// Feature propagation level 2 → level 1 (MLP widths).
    pub fp2_widths: Vec<usize>,
    /// Feature propagation level 1 → input points (MLP widths).
    pub fp1_widths: Vec<usize>,
    /// Hidden widths of the per-point head (its output is 6: flow 3, projection 3).
    pub head_widths: Vec<usize>,
    /// Hidden widths of the articulation-type head (its output is 2 logits).
    pub class_widths: Vec<usize>,
}

impl Default for ModelConfig {
    fn default() -> Self {
        ModelConfig {
            num_points: 1200,
            centre: InputCentre::Cloud,
            sa1: SetAbstractionConfig {
                ratio: 0.2,
                radius_m: 0.1,
                neighbours: 32,
                widths: vec![32, 32, 64],
            },
            sa2: SetAbstractionConfig {
                ratio: 0.25,
                radius_m: 0.25,
                neighbours: 32,
                widths: vec![64, 64, 128],
            },
            global_widths: vec![128, 256],
            fp3_widths: vec![128, 128],
            fp2_widths: vec![128, 128],
            fp1_widths: vec![128, 64],
            head_widths: vec![64],
            class_widths: vec![64],
        }
    }
}

/// Why a configuration cannot build a network.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A field is out of range.
    #[error("model config: {field} {reason}")]
    Invalid {
        /// Field name.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
}

impl ModelConfig {
    /// A small network for tests (same structure, narrow layers, few points).
    pub fn tiny(num_points: usize) -> Self {
        ModelConfig {
            num_points,
            centre: InputCentre::Cloud,
            sa1: SetAbstractionConfig {
                ratio: 0.25,
                radius_m: 0.3,
                neighbours: 8,
                widths: vec![8, 16],
            },
            sa2: SetAbstractionConfig {
                ratio: 0.5,
                radius_m: 0.6,
                neighbours: 8,
                widths: vec![16],
            },
            global_widths: vec![16],
            fp3_widths: vec![16],
            fp2_widths: vec![16],
            fp1_widths: vec![16],
            head_widths: vec![16],
            class_widths: vec![8],
        }
    }

    /// The sizes of FlowBot3D's published network (a PointNet++ segmentation network: SA ratios
    /// 0.2 / 0.25, radii 0.2 / 0.4 m, 64 neighbours, widths up to 1,024), on this project's
    /// 1,200-point clouds. Used to measure what the default's smaller sizes save
    /// (`examples/bench.rs`); no shipped weights use it.
    pub fn flowbot3d_size() -> Self {
        let mut cfg = Self::default();
        cfg.sa1.radius_m = 0.2;
        cfg.sa1.neighbours = 64;
        cfg.sa1.widths = vec![64, 64, 128];
        cfg.sa2.radius_m = 0.4;
        cfg.sa2.neighbours = 64;
        cfg.sa2.widths = vec![128, 128, 256];
        cfg.global_widths = vec![256, 512, 1024];
        cfg.fp3_widths = vec![256, 256];
        cfg.fp2_widths = vec![256, 128];
        cfg.fp1_widths = vec![128, 128, 128];
        cfg.head_widths = vec![128];
        cfg
    }

    /// Level-1 centroids per cloud.
    pub fn level1_points(&self) -> usize {
        ((self.num_points as f32 * self.sa1.ratio).round() as usize).max(1)
    }

    /// Level-2 centroids per cloud.
    pub fn level2_points(&self) -> usize {
        ((self.level1_points() as f32 * self.sa2.ratio).round() as usize).max(1)
    }

    /// Check ranges (non-empty widths, positive radii and counts).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field: &'static str, reason: &str| {
            Err(ConfigError::Invalid {
                field,
                reason: reason.to_string(),
            })
        };
        if self.num_points < 4 {
            return bad("num_points", "must be at least 4");
        }
        for (name, sa) in [("sa1", &self.sa1), ("sa2", &self.sa2)] {
            if !(sa.ratio > 0.0 && sa.ratio <= 1.0) {
                return bad(name, "ratio must be in (0, 1]");
            }
            if !(sa.radius_m > 0.0 && sa.radius_m.is_finite()) {
                return bad(name, "radius_m must be positive");
            }
            if sa.neighbours == 0 {
                return bad(name, "neighbours must be positive");
            }
            if sa.widths.is_empty() || sa.widths.contains(&0) {
                return bad(name, "widths must be non-empty and positive");
            }
        }
        for (name, w) in [
            ("global_widths", &self.global_widths),
            ("fp3_widths", &self.fp3_widths),
            ("fp2_widths", &self.fp2_widths),
            ("fp1_widths", &self.fp1_widths),
        ] {
            if w.is_empty() || w.contains(&0) {
                return bad(name, "must be non-empty and positive");
            }
        }
        if self.head_widths.contains(&0) {
            return bad("head_widths", "must be positive");
        }
        if self.class_widths.contains(&0) {
            return bad("class_widths", "must be positive");
        }
        Ok(())
    }
}
