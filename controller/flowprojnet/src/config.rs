//! Network configuration: cloud size, set-abstraction levels, feature-propagation and head widths.

use std::path::Path;

use serde::{Deserialize, Serialize};

/// Most points per cloud ([`ModelConfig::num_points`]; the level-1 and level-2 centroids are at
/// most this many too, their ratios being at most 1) [points]. The default uses 1,200.
pub const MAX_POINTS: usize = 65_536;
/// Most channels of any layer (every entry of every `*_widths` list) [channels]. The default's
/// widest layer has 256, FlowBot3D's published network 1,024.
pub const MAX_WIDTH: usize = 4096;
/// Most layers of one MLP (length of every `*_widths` list) [layers]. The default has 3.
pub const MAX_LAYERS: usize = 16;
/// Most neighbours per centroid of a set abstraction ([`SetAbstractionConfig::neighbours`])
/// [points]. The default uses 32, FlowBot3D's network 64.
pub const MAX_NEIGHBOURS: usize = 256;
/// Largest ball-query radius ([`SetAbstractionConfig::radius_m`]) [m]. The clouds span about 2 m;
/// the default uses 0.1 and 0.25 m.
pub const MAX_RADIUS_M: f32 = 10.0;
/// Most trainable values of the whole network (weights and biases) [f32 values, 4 bytes each:
/// 256 MiB]. The default has about 0.22 million, FlowBot3D's size about 2 million.
pub const MAX_PARAMETERS: usize = 64 << 20;
/// Most values one layer produces for one cloud (its rows, e.g. level-1 centroids × neighbours,
/// times its width) [f32 values, 4 bytes each: 256 MiB]. The default's largest layer produces
/// about 0.5 million (240 centroids × 32 neighbours × 64), FlowBot3D's size about 2 million.
pub const MAX_ACTIVATIONS_PER_CLOUD: usize = 64 << 20;

/// One set-abstraction level: farthest-point-sampled centroids, a ball query around each, and a
/// shared per-neighbour MLP followed by a max over the neighbours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetAbstractionConfig {
    /// Centroids as a fraction of the previous level's points, in (0, 1].
    pub ratio: f32,
    /// Ball-query radius [m], finite, in (0, [`MAX_RADIUS_M`]].
    pub radius_m: f32,
    /// Neighbours per centroid (the ball is padded by repeating the first neighbour found),
    /// 1 ..= [`MAX_NEIGHBOURS`].
    pub neighbours: usize,
    /// MLP widths; the last one is the level's feature width (1 ..= [`MAX_LAYERS`] layers of
    /// 1 ..= [`MAX_WIDTH`] channels).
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

/// The whole FlowProjNet. Every size is bounded ([`ModelConfig::validate`]: the `MAX_*`
/// constants of this module); unknown fields are refused when it is read from JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Points per cloud the network sees, 4 ..= [`MAX_POINTS`].
    pub num_points: usize,
    /// What each cloud is centred on.
    #[serde(default)]
    pub centre: InputCentre,
    /// Set-abstraction level 1 (from the input points).
    pub sa1: SetAbstractionConfig,
    /// Set-abstraction level 2 (from the level-1 centroids).
    pub sa2: SetAbstractionConfig,
    /// MLP widths of the global set abstraction over all level-2 centroids (1 ..= [`MAX_LAYERS`]
    /// layers of 1 ..= [`MAX_WIDTH`] channels, as every list below).
    pub global_widths: Vec<usize>,
    /// Feature propagation global → level 2 (MLP widths, at least one).
    pub fp3_widths: Vec<usize>,
    /// Feature propagation level 2 → level 1 (MLP widths, at least one).
    pub fp2_widths: Vec<usize>,
    /// Feature propagation level 1 → input points (MLP widths, at least one).
    pub fp1_widths: Vec<usize>,
    /// Hidden widths of the per-point head (its output is 6: flow 3, projection 3); may be empty.
    pub head_widths: Vec<usize>,
    /// Hidden widths of the articulation-type head (its output is 2 logits); may be empty.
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

/// Why a configuration cannot be read or cannot build a network.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A field is out of range.
    #[error("model config: {field} {reason}")]
    Invalid {
        /// Field name, dotted for nested fields (`sa1.neighbours`, `fp2_widths[1]`).
        field: String,
        /// What is wrong, with the bound.
        reason: String,
    },
    /// The file cannot be read.
    #[error("model config {file}: {message}")]
    Read {
        /// The file.
        file: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not a model configuration (bad JSON, a missing or unknown field, a value of
    /// the wrong type); serde's message names the field and the line.
    #[error("model config {file}: {message}")]
    Parse {
        /// The file (or what the text came from).
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A configuration read from `file` is out of range.
    #[error("{file}: {source}")]
    InFile {
        /// The file (or what the text came from).
        file: String,
        /// What is wrong ([`ConfigError::Invalid`]).
        source: Box<ConfigError>,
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

    /// Read a configuration from JSON text and check it ([`ModelConfig::validate`]). Unknown
    /// fields are errors; `file` names the text's origin in every error.
    pub fn from_json_str(text: &str, file: &str) -> Result<Self, ConfigError> {
        let cfg: ModelConfig = serde_json::from_str(text).map_err(|e| ConfigError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        cfg.validate().map_err(|e| ConfigError::InFile {
            file: file.to_string(),
            source: Box::new(e),
        })?;
        Ok(cfg)
    }

    /// Read a JSON file ([`ModelConfig::from_json_str`]: unknown fields and out-of-range values
    /// are errors naming the file and the field).
    pub fn from_json_file(path: &Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Self::from_json_str(&text, &file)
    }

    /// Trainable values (weights and biases) of the network this configuration builds, saturating
    /// at `usize::MAX` (call after the per-field checks of [`ModelConfig::validate`]).
    pub fn parameter_count(&self) -> usize {
        let dense = |d_in: usize, d_out: usize, bias: bool| {
            d_in.saturating_mul(d_out)
                .saturating_add(if bias { d_out } else { 0 })
        };
        let chain = |d_in: usize, widths: &[usize]| {
            let mut d = d_in;
            let mut n = 0usize;
            for &w in widths {
                n = n.saturating_add(dense(d, w, true));
                d = w;
            }
            n
        };
        let last = |w: &[usize]| w.last().copied().unwrap_or(0);
        // First layers split in two (see `model.rs`): the relative-position / coarse part with the
        // bias, the feature / skip part without.
        let split = |c_a: usize, c_b: usize, widths: &[usize]| match widths.split_first() {
            Some((&w0, rest)) => dense(c_a, w0, true)
                .saturating_add(dense(c_b, w0, false))
                .saturating_add(chain(w0, rest)),
            None => 0,
        };
        let head = |d_in: usize, hidden: &[usize], d_out: usize| {
            let d = hidden.last().copied().unwrap_or(d_in);
            chain(d_in, hidden).saturating_add(dense(d, d_out, true))
        };
        let (c1, c2, c3) = (
            last(&self.sa1.widths),
            last(&self.sa2.widths),
            last(&self.global_widths),
        );
        let (f3, f2, f1) = (
            last(&self.fp3_widths),
            last(&self.fp2_widths),
            last(&self.fp1_widths),
        );
        [
            split(3, 1, &self.sa1.widths),
            split(3, c1, &self.sa2.widths),
            split(3, c2, &self.global_widths),
            split(c3, c2, &self.fp3_widths),
            split(f3, c1, &self.fp2_widths),
            split(f2, 4, &self.fp1_widths),
            head(f1, &self.head_widths, 6),
            head(c3, &self.class_widths, 2),
        ]
        .into_iter()
        .fold(0usize, usize::saturating_add)
    }

    /// Check every field against its range (the `MAX_*` constants of this module): counts and
    /// widths positive and bounded, ratios in (0, 1], radii finite, positive and bounded, and the
    /// network's size ([`MAX_PARAMETERS`]) and per-cloud layer outputs
    /// ([`MAX_ACTIVATIONS_PER_CLOUD`]) bounded, so that no configuration read from a file can ask
    /// for more memory than a training machine has. The error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field: String, reason: String| Err(ConfigError::Invalid { field, reason });
        if !(4..=MAX_POINTS).contains(&self.num_points) {
            return bad(
                "num_points".into(),
                format!(
                    "is {}, must be in 4 ..= {MAX_POINTS} [points]",
                    self.num_points
                ),
            );
        }
        let widths = |name: &str, w: &[usize], may_be_empty: bool| -> Result<(), ConfigError> {
            if w.is_empty() && !may_be_empty {
                return bad(name.into(), "must have at least one layer".into());
            }
            if w.len() > MAX_LAYERS {
                return bad(
                    name.into(),
                    format!("has {} layers, at most {MAX_LAYERS} allowed", w.len()),
                );
            }
            for (i, &x) in w.iter().enumerate() {
                if !(1..=MAX_WIDTH).contains(&x) {
                    return bad(
                        format!("{name}[{i}]"),
                        format!("is {x}, must be in 1 ..= {MAX_WIDTH} [channels]"),
                    );
                }
            }
            Ok(())
        };
        for (name, sa) in [("sa1", &self.sa1), ("sa2", &self.sa2)] {
            if !(sa.ratio > 0.0 && sa.ratio <= 1.0) {
                return bad(
                    format!("{name}.ratio"),
                    format!("is {}, must be in (0, 1]", sa.ratio),
                );
            }
            if !(sa.radius_m > 0.0 && sa.radius_m <= MAX_RADIUS_M) {
                return bad(
                    format!("{name}.radius_m"),
                    format!(
                        "is {}, must be finite and in (0, {MAX_RADIUS_M}] [m]",
                        sa.radius_m
                    ),
                );
            }
            if !(1..=MAX_NEIGHBOURS).contains(&sa.neighbours) {
                return bad(
                    format!("{name}.neighbours"),
                    format!(
                        "is {}, must be in 1 ..= {MAX_NEIGHBOURS} [points]",
                        sa.neighbours
                    ),
                );
            }
            widths(&format!("{name}.widths"), &sa.widths, false)?;
        }
        for (name, w, may_be_empty) in [
            ("global_widths", &self.global_widths, false),
            ("fp3_widths", &self.fp3_widths, false),
            ("fp2_widths", &self.fp2_widths, false),
            ("fp1_widths", &self.fp1_widths, false),
            ("head_widths", &self.head_widths, true),
            ("class_widths", &self.class_widths, true),
        ] {
            widths(name, w, may_be_empty)?;
        }
        let params = self.parameter_count();
        if params > MAX_PARAMETERS {
            return bad(
                "widths".into(),
                format!(
                    "give {params} parameters, at most {MAX_PARAMETERS} allowed (narrower or fewer layers)"
                ),
            );
        }
        // Rows each layer runs on, per cloud (all within `MAX_POINTS × MAX_NEIGHBOURS`).
        let (n, m1, m2) = (self.num_points, self.level1_points(), self.level2_points());
        let max = |w: &[usize]| w.iter().copied().max().unwrap_or(0);
        for (name, rows, width) in [
            (
                "sa1",
                m1.saturating_mul(self.sa1.neighbours),
                max(&self.sa1.widths),
            ),
            (
                "sa2",
                m2.saturating_mul(self.sa2.neighbours),
                max(&self.sa2.widths),
            ),
            ("global_widths", m2, max(&self.global_widths)),
            ("fp3_widths", m2, max(&self.fp3_widths)),
            ("fp2_widths", m1, max(&self.fp2_widths)),
            ("fp1_widths", n, max(&self.fp1_widths)),
            ("head_widths", n, max(&self.head_widths)),
        ] {
            let values = rows.saturating_mul(width);
            if values > MAX_ACTIVATIONS_PER_CLOUD {
                return bad(
                    name.into(),
                    format!(
                        "produce {rows} rows × {width} channels = {values} values per cloud, at most {MAX_ACTIVATIONS_PER_CLOUD} allowed"
                    ),
                );
            }
        }
        Ok(())
    }
}
