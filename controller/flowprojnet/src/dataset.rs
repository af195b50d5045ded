//! The training-data format: safetensors shards of fixed-size point clouds with labels, and a JSON
//! index.
//!
//! # Layout on disk
//!
//! A dataset is a folder:
//!
//! ```text
//! DIR/index.json                      the [`DatasetIndex`] (written atomically: tmp file + rename)
//! DIR/<split>/<instance id>.safetensors   one shard per object instance (e.g. train/microwave-0007.safetensors)
//! ```
//!
//! Splits are `train` (training instances of the 11 training categories), `val` (their novel test
//! instances) and `test` (the 10 held-out categories).
//!
//! # Shards
//!
//! A shard is one [safetensors](https://github.com/huggingface/safetensors) file holding `S`
//! samples of `N` points each (`N` is the same for every sample of a shard, and for every shard of a
//! dataset: [`DatasetIndex::num_points`]). All numbers are little-endian. Tensors:
//!
//! | tensor | dtype | shape | content |
//! |---|---|---|---|
//! | `points` | F32 | [S, N, 3] | observed points, world frame [m] |
//! | `mask` | U8 | [S, N] | 1 on points of the target part, 0 elsewhere |
//! | `flow` | F32 | [S, N, 3] | Articulation Flow f_p, world frame [unitless]; 0 off the part |
//! | `projection` | F32 | [S, N, 3] | Articulation Projection r_p, world frame [m]; 0 off the part |
//! | `joint_type` | U8 | [S] | 0 revolute, 1 prismatic |
//! | `axis` | F32 | [S, 3] | unit joint axis, world frame, oriented so that opening is positive motion about / along it |
//! | `origin` | F32 | [S, 3] | a point on the joint axis (the joint anchor), world frame [m] |
//! | `joint_fraction` | F32 | [S] | target joint's opening: 0 closed … 1 open (fraction of its range) |
//! | `instance` | U32 | [S] | position of the sample's object in [`DatasetIndex::instances`] |
//! | `camera_position` | F32 | [S, 3] | depth camera centre, world frame [m] |
//! | `num_valid` | U32 | [S] | number of distinct observed points, 1 ≤ num_valid ≤ N |
//!
//! and the header's `__metadata__` is `{"format": "flowbot-flowprojnet-dataset", "version": "1"}`.
//!
//! ## Labels
//!
//! With the unit axis ω (as stored in `axis`) through the origin v (`origin`), for a point p of the
//! target part (`mask` = 1):
//!
//! * prismatic: f_p = ω;
//! * revolute: f_p = ω × (p − v) / max_q ‖ω × (q − v)‖, the maximum over the sample's part points,
//!   so the longest flow vector on the observed part has unit length;
//! * projection: r_p = (ωωᵀ − I)(p − v), the vector from p to its foot on the axis [m].
//!
//! Off the part (`mask` = 0) flow and projection are exactly zero.
//!
//! ## Padding
//!
//! When fewer than N points were observed, the first `num_valid` entries are the observed points
//! and entry i ≥ `num_valid` repeats entry `i % num_valid` (points, mask, flow and projection
//! alike). A network that pools with max (PointNet++) is unaffected by the repetition; a loss
//! should weight only the first `num_valid` points, or every point equally.
//!
//! All float values are finite. [`read_shard`] checks every rule above and names the file, tensor,
//! sample and point of the first violation; [`write_shard`] checks them before writing and writes
//! atomically (a temporary file renamed into place), so a shard that exists is complete.
//!
//! The file is long (about 1,500 lines, 550 of them tests) because the writer, the reader and
//! the checks of every rule above share one layout: splitting them would split the format.

use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use safetensors::{Dtype, SafeTensors};
use serde::{Deserialize, Serialize};

/// Value of the `format` key of a shard's `__metadata__`.
pub const FORMAT_NAME: &str = "flowbot-flowprojnet-dataset";
/// Version of the format this module reads and writes (shards' `version` key and
/// [`DatasetIndex::version`]).
pub const FORMAT_VERSION: u32 = 1;
/// Most points per sample a shard may hold (N), the network's bound
/// ([`crate::config::MAX_POINTS`]) [points].
pub const MAX_POINTS: usize = crate::config::MAX_POINTS;
/// File name of the index inside a dataset folder.
pub const INDEX_FILE: &str = "index.json";
/// File name extension of shards.
pub const SHARD_EXTENSION: &str = "safetensors";

/// Tolerance on the length of `axis` (|‖axis‖ − 1|).
const AXIS_NORM_TOLERANCE: f32 = 1e-3;

/// One training sample: a fixed-size point cloud with the target part's mask and labels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Observed points, world frame [m]; N entries, padded as described in the module docs.
    pub points: Vec<[f32; 3]>,
    /// 1 on points of the target part, 0 elsewhere (N entries).
    pub mask: Vec<u8>,
    /// Articulation Flow per point [unitless], zero off the part (N entries).
    pub flow: Vec<[f32; 3]>,
    /// Articulation Projection per point [m], zero off the part (N entries).
    pub projection: Vec<[f32; 3]>,
    /// 0 revolute, 1 prismatic.
    pub joint_type: u8,
    /// Unit joint axis, world frame, oriented so that opening is positive motion.
    pub axis: [f32; 3],
    /// A point on the joint axis, world frame [m].
    pub origin: [f32; 3],
    /// Opening of the target joint: 0 closed … 1 open.
    pub joint_fraction: f32,
    /// Position of the object in [`DatasetIndex::instances`].
    pub instance: u32,
    /// Depth camera centre, world frame [m].
    pub camera_position: [f32; 3],
    /// Number of distinct observed points (the rest is padding), 1 ≤ num_valid ≤ N.
    pub num_valid: u32,
}

/// Joint type code of a revolute joint in [`Sample::joint_type`].
pub const JOINT_REVOLUTE: u8 = 0;
/// Joint type code of a prismatic joint in [`Sample::joint_type`].
pub const JOINT_PRISMATIC: u8 = 1;

/// What is wrong with one sample (see [`Sample::validate`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleIssue {
    /// A float is NaN or infinite.
    #[error("tensor '{tensor}'{}: value {value} is not finite", point_suffix(*.point))]
    NonFinite {
        /// Tensor (field) name.
        tensor: &'static str,
        /// Point index for per-point tensors.
        point: Option<usize>,
        /// The offending value.
        value: f32,
    },
    /// Any other broken rule of the format.
    #[error("tensor '{tensor}'{}: {reason}", point_suffix(*.point))]
    Invalid {
        /// Tensor (field) name.
        tensor: &'static str,
        /// Point index for per-point tensors.
        point: Option<usize>,
        /// The rule that is broken.
        reason: String,
    },
}

fn point_suffix(point: Option<usize>) -> String {
    point.map(|p| format!(" point {p}")).unwrap_or_default()
}

/// Errors of reading and writing datasets; every message names the file, and the tensor where one
/// is involved.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// The file cannot be read, written or renamed.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not a valid safetensors file (truncated, corrupt header, bad offsets).
    #[error("{file}: not a valid safetensors file (truncated or corrupt): {message}")]
    Corrupt {
        /// The file.
        file: PathBuf,
        /// What the parser reported.
        message: String,
    },
    /// The header lacks the `format` / `version` metadata, or they are not this format's.
    #[error("{file}: __metadata__ key '{key}' is {found:?}, expected {expected:?}")]
    BadMetadata {
        /// The file.
        file: PathBuf,
        /// Metadata key.
        key: &'static str,
        /// Value found (None: missing).
        found: Option<String>,
        /// Value expected.
        expected: String,
    },
    /// The file's format version is not [`FORMAT_VERSION`].
    #[error("{file}: unknown format version {found:?} (this reader knows version {known})")]
    UnknownVersion {
        /// The file.
        file: PathBuf,
        /// Version found.
        found: String,
        /// The version this code reads.
        known: u32,
    },
    /// A required tensor is not in the shard.
    #[error("{file}: missing tensor '{tensor}'")]
    MissingTensor {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: &'static str,
    },
    /// A tensor has the wrong element type.
    #[error("{file}: tensor '{tensor}' has dtype {found}, expected {expected}")]
    WrongDtype {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: &'static str,
        /// Dtype expected.
        expected: String,
        /// Dtype found.
        found: String,
    },
    /// A tensor has the wrong rank or a wrong fixed dimension.
    #[error("{file}: tensor '{tensor}' has shape {found:?}, expected {expected}")]
    WrongShape {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: &'static str,
        /// Shape expected, e.g. "[S, N, 3]".
        expected: &'static str,
        /// Shape found.
        found: Vec<usize>,
    },
    /// A tensor's sample count S or point count N differs from that of `points`.
    #[error("{file}: tensor '{tensor}' has {dim} = {found}, but 'points' has {dim} = {expected}")]
    Inconsistent {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: &'static str,
        /// "S" (samples) or "N" (points).
        dim: &'static str,
        /// Size from `points`.
        expected: usize,
        /// Size of this tensor.
        found: usize,
    },
    /// A float is NaN or infinite.
    #[error("{file}: tensor '{tensor}' sample {sample}{}: value {value} is not finite", point_suffix(*.point))]
    NonFinite {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: &'static str,
        /// Sample index in the shard.
        sample: usize,
        /// Point index for per-point tensors.
        point: Option<usize>,
        /// The offending value.
        value: f32,
    },
    /// Any other broken rule of the format (mask values, zero labels off the part, padding, …).
    #[error("{file}: tensor '{tensor}' sample {sample}{}: {reason}", point_suffix(*.point))]
    InvalidSample {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: &'static str,
        /// Sample index in the shard.
        sample: usize,
        /// Point index for per-point tensors.
        point: Option<usize>,
        /// The rule that is broken.
        reason: String,
    },
    /// Samples of one shard have different point counts.
    #[error("{file}: sample {sample} has {found} points, sample 0 has {expected}")]
    MixedPointCounts {
        /// The file.
        file: PathBuf,
        /// Sample index.
        sample: usize,
        /// Points of sample 0.
        expected: usize,
        /// Points of this sample.
        found: usize,
    },
    /// A size in the header is beyond what this format allows, or what memory can hold.
    #[error("{file}: tensor '{tensor}' has {dim} = {found}, at most {max} allowed")]
    TooLarge {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: &'static str,
        /// "S" (samples) or "N" (points).
        dim: &'static str,
        /// Size in the file.
        found: usize,
        /// The bound ([`MAX_POINTS`] for N; for S, what could be allocated).
        max: usize,
    },
    /// The index cannot be parsed or serialised.
    #[error("{file}: {message}")]
    Index {
        /// The index file.
        file: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl DatasetError {
    fn from_issue(file: &Path, sample: usize, issue: SampleIssue) -> Self {
        match issue {
            SampleIssue::NonFinite {
                tensor,
                point,
                value,
            } => DatasetError::NonFinite {
                file: file.to_path_buf(),
                tensor,
                sample,
                point,
                value,
            },
            SampleIssue::Invalid {
                tensor,
                point,
                reason,
            } => DatasetError::InvalidSample {
                file: file.to_path_buf(),
                tensor,
                sample,
                point,
                reason,
            },
        }
    }
}

fn finite3(tensor: &'static str, point: Option<usize>, v: &[f32; 3]) -> Result<(), SampleIssue> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(SampleIssue::NonFinite {
            tensor,
            point,
            value,
        }),
        None => Ok(()),
    }
}

fn invalid(tensor: &'static str, point: Option<usize>, reason: impl Into<String>) -> SampleIssue {
    SampleIssue::Invalid {
        tensor,
        point,
        reason: reason.into(),
    }
}

impl Sample {
    /// Number of points N (padding included).
    pub fn num_points(&self) -> usize {
        self.points.len()
    }

    /// Number of points on the target part among the distinct (unpadded) points.
    pub fn part_points(&self) -> usize {
        let valid = (self.num_valid as usize).min(self.mask.len());
        self.mask[..valid].iter().filter(|m| **m == 1).count()
    }

    /// Check every rule of the format (module docs): lengths, finiteness, codes, unit axis, zero
    /// labels off the part and the padding rule.
    pub fn validate(&self) -> Result<(), SampleIssue> {
        let n = self.points.len();
        if n == 0 {
            return Err(invalid("points", None, "no points (N = 0)"));
        }
        for (tensor, len) in [
            ("mask", self.mask.len()),
            ("flow", self.flow.len()),
            ("projection", self.projection.len()),
        ] {
            if len != n {
                return Err(invalid(
                    tensor,
                    None,
                    format!("{len} entries, 'points' has {n}"),
                ));
            }
        }
        for (tensor, values) in [
            ("points", &self.points),
            ("flow", &self.flow),
            ("projection", &self.projection),
        ] {
            for (i, v) in values.iter().enumerate() {
                finite3(tensor, Some(i), v)?;
            }
        }
        finite3("axis", None, &self.axis)?;
        finite3("origin", None, &self.origin)?;
        finite3("camera_position", None, &self.camera_position)?;
        if !self.joint_fraction.is_finite() {
            return Err(SampleIssue::NonFinite {
                tensor: "joint_fraction",
                point: None,
                value: self.joint_fraction,
            });
        }
        if !(0.0..=1.0).contains(&self.joint_fraction) {
            return Err(invalid(
                "joint_fraction",
                None,
                format!("{} is outside [0, 1]", self.joint_fraction),
            ));
        }
        if self.joint_type > JOINT_PRISMATIC {
            return Err(invalid(
                "joint_type",
                None,
                format!(
                    "{} is neither 0 (revolute) nor 1 (prismatic)",
                    self.joint_type
                ),
            ));
        }
        let norm = self.axis.iter().map(|x| x * x).sum::<f32>().sqrt();
        if (norm - 1.0).abs() > AXIS_NORM_TOLERANCE {
            return Err(invalid(
                "axis",
                None,
                format!("length {norm} is not 1 (±{AXIS_NORM_TOLERANCE})"),
            ));
        }
        let valid = self.num_valid as usize;
        if valid == 0 || valid > n {
            return Err(invalid(
                "num_valid",
                None,
                format!("{valid} is outside 1 … N = {n}"),
            ));
        }
        for i in 0..n {
            let m = self.mask[i];
            if m > 1 {
                return Err(invalid("mask", Some(i), format!("{m} is neither 0 nor 1")));
            }
            if m == 0 {
                if self.flow[i] != [0.0; 3] {
                    return Err(invalid("flow", Some(i), "not zero off the part (mask 0)"));
                }
                if self.projection[i] != [0.0; 3] {
                    return Err(invalid(
                        "projection",
                        Some(i),
                        "not zero off the part (mask 0)",
                    ));
                }
            }
            if i >= valid {
                let j = i % valid;
                let why = || format!("padding entry differs from entry {j} (num_valid {valid})");
                if self.points[i] != self.points[j] {
                    return Err(invalid("points", Some(i), why()));
                }
                if self.mask[i] != self.mask[j] {
                    return Err(invalid("mask", Some(i), why()));
                }
                if self.flow[i] != self.flow[j] {
                    return Err(invalid("flow", Some(i), why()));
                }
                if self.projection[i] != self.projection[j] {
                    return Err(invalid("projection", Some(i), why()));
                }
            }
        }
        Ok(())
    }
}

/// The dataset's table of contents (`index.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetIndex {
    /// Format version ([`FORMAT_VERSION`]).
    pub version: u32,
    /// Points per sample N (every shard), 1 ..= [`MAX_POINTS`] ([`read_index`] checks).
    pub num_points: usize,
    /// Seed the dataset was generated from.
    pub seed: u64,
    /// Every object instance the dataset may refer to; [`Sample::instance`] indexes this list.
    pub instances: Vec<InstanceInfo>,
    /// Every shard, its split and its sample count.
    pub shards: Vec<ShardInfo>,
    /// Generator settings and statistics (free-form).
    pub generator: serde_json::Value,
}

/// One object instance.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InstanceInfo {
    /// Instance id, e.g. `microwave-0007`.
    pub id: String,
    /// Category, e.g. `microwave`.
    pub category: String,
    /// Dataset split: `train`, `val` or `test`.
    pub split: String,
    /// Target joint type: 0 revolute, 1 prismatic.
    pub joint_type: u8,
}

/// One shard file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// Path relative to the dataset folder, `/`-separated (e.g. `train/microwave-0007.safetensors`).
    pub file: String,
    /// Dataset split: `train`, `val` or `test`.
    pub split: String,
    /// Samples in the shard (S).
    pub samples: usize,
}

impl DatasetIndex {
    /// The shards of one split, in index order.
    pub fn shards_of<'a>(&'a self, split: &'a str) -> impl Iterator<Item = &'a ShardInfo> + 'a {
        self.shards.iter().filter(move |s| s.split == split)
    }

    /// Total samples of one split.
    pub fn samples_in(&self, split: &str) -> usize {
        self.shards_of(split).map(|s| s.samples).sum()
    }

    /// Path of a shard inside the dataset folder `dir`.
    pub fn shard_path(dir: &Path, shard: &ShardInfo) -> PathBuf {
        shard
            .file
            .split('/')
            .fold(dir.to_path_buf(), |p, c| p.join(c))
    }

    /// The instance with this id and its position in [`DatasetIndex::instances`].
    pub fn instance(&self, id: &str) -> Option<(u32, &InstanceInfo)> {
        self.instances
            .iter()
            .enumerate()
            .find(|(_, i)| i.id == id)
            .map(|(k, i)| (k as u32, i))
    }
}

/// Write `bytes` to `path` through a temporary file in the same folder and a rename, so readers
/// see either the old file or the complete new one.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), DatasetError> {
    let io = |source| DatasetError::Io {
        file: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map_or_else(|| "file".to_string(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let result = write_and_rename(&tmp, path, bytes);
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(io)
}

fn write_and_rename(tmp: &Path, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = fs::File::create(tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    fs::rename(tmp, path)
}

/// Read `dir/index.json`.
pub fn read_index(dir: &Path) -> Result<DatasetIndex, DatasetError> {
    let file = dir.join(INDEX_FILE);
    let text = fs::read_to_string(&file).map_err(|source| DatasetError::Io {
        file: file.clone(),
        source,
    })?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| DatasetError::Index {
            file: file.clone(),
            message: format!("not valid JSON: {e}"),
        })?;
    match value.get("version").and_then(serde_json::Value::as_u64) {
        Some(v) if v == FORMAT_VERSION as u64 => {}
        other => {
            return Err(DatasetError::UnknownVersion {
                file,
                found: other.map_or_else(|| "missing".into(), |v| v.to_string()),
                known: FORMAT_VERSION,
            });
        }
    }
    let index: DatasetIndex = serde_json::from_value(value).map_err(|e| DatasetError::Index {
        file: file.clone(),
        message: format!("not a dataset index: {e}"),
    })?;
    if !(1..=MAX_POINTS).contains(&index.num_points) {
        return Err(DatasetError::Index {
            file,
            message: format!(
                "num_points is {}, must be in 1 ..= {MAX_POINTS} [points]",
                index.num_points
            ),
        });
    }
    Ok(index)
}

/// Write `dir/index.json` atomically (temporary file + rename).
pub fn write_index(dir: &Path, index: &DatasetIndex) -> Result<(), DatasetError> {
    let file = dir.join(INDEX_FILE);
    let mut text = serde_json::to_vec_pretty(index).map_err(|e| DatasetError::Index {
        file: file.clone(),
        message: format!("cannot serialise: {e}"),
    })?;
    text.push(b'\n');
    write_atomically(&file, &text)
}

/// Expected rank of a tensor: per-sample scalar, per-sample vector, per-point scalar, per-point
/// vector.
#[derive(Clone, Copy)]
enum Layout {
    /// [S]
    Scalar,
    /// [S, 3]
    Vec3,
    /// [S, N]
    PerPoint,
    /// [S, N, 3]
    PerPoint3,
}

impl Layout {
    fn text(self) -> &'static str {
        match self {
            Layout::Scalar => "[S]",
            Layout::Vec3 => "[S, 3]",
            Layout::PerPoint => "[S, N]",
            Layout::PerPoint3 => "[S, N, 3]",
        }
    }
}

/// The tensors of a shard: name, dtype, layout (the order they are stored in the file).
const TENSORS: [(&str, Dtype, Layout); 11] = [
    ("points", Dtype::F32, Layout::PerPoint3),
    ("flow", Dtype::F32, Layout::PerPoint3),
    ("projection", Dtype::F32, Layout::PerPoint3),
    ("axis", Dtype::F32, Layout::Vec3),
    ("origin", Dtype::F32, Layout::Vec3),
    ("camera_position", Dtype::F32, Layout::Vec3),
    ("joint_fraction", Dtype::F32, Layout::Scalar),
    ("instance", Dtype::U32, Layout::Scalar),
    ("num_valid", Dtype::U32, Layout::Scalar),
    ("mask", Dtype::U8, Layout::PerPoint),
    ("joint_type", Dtype::U8, Layout::Scalar),
];

fn dtype_name(d: Dtype) -> &'static str {
    match d {
        Dtype::F32 => "F32",
        Dtype::U32 => "U32",
        Dtype::U8 => "U8",
        _ => "other",
    }
}

fn f32s<'a>(it: impl Iterator<Item = &'a f32>, out: &mut Vec<u8>) {
    for x in it {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

/// The bytes of tensor `name` for `samples` (little-endian).
fn tensor_bytes(name: &str, samples: &[Sample]) -> Vec<u8> {
    let mut out = Vec::new();
    for s in samples {
        match name {
            "points" => f32s(s.points.iter().flatten(), &mut out),
            "flow" => f32s(s.flow.iter().flatten(), &mut out),
            "projection" => f32s(s.projection.iter().flatten(), &mut out),
            "axis" => f32s(s.axis.iter(), &mut out),
            "origin" => f32s(s.origin.iter(), &mut out),
            "camera_position" => f32s(s.camera_position.iter(), &mut out),
            "joint_fraction" => out.extend_from_slice(&s.joint_fraction.to_le_bytes()),
            "instance" => out.extend_from_slice(&s.instance.to_le_bytes()),
            "num_valid" => out.extend_from_slice(&s.num_valid.to_le_bytes()),
            "mask" => out.extend_from_slice(&s.mask),
            "joint_type" => out.push(s.joint_type),
            _ => {}
        }
    }
    out
}

/// Write a shard atomically (temporary file + rename). The samples are checked first
/// ([`Sample::validate`], one N for all). The header's keys are sorted, so the same samples give
/// the same bytes.
pub fn write_shard(path: &Path, samples: &[Sample]) -> Result<(), DatasetError> {
    let n = samples.first().map_or(0, Sample::num_points);
    for (k, s) in samples.iter().enumerate() {
        if s.num_points() != n {
            return Err(DatasetError::MixedPointCounts {
                file: path.to_path_buf(),
                sample: k,
                expected: n,
                found: s.num_points(),
            });
        }
        s.validate()
            .map_err(|issue| DatasetError::from_issue(path, k, issue))?;
    }
    let s_count = samples.len();
    let mut header = serde_json::Map::new();
    let mut meta = serde_json::Map::new();
    meta.insert("format".into(), FORMAT_NAME.into());
    meta.insert("version".into(), FORMAT_VERSION.to_string().into());
    header.insert("__metadata__".into(), meta.into());
    let mut data = Vec::new();
    for (name, dtype, layout) in TENSORS {
        let bytes = tensor_bytes(name, samples);
        let shape: Vec<usize> = match layout {
            Layout::Scalar => vec![s_count],
            Layout::Vec3 => vec![s_count, 3],
            Layout::PerPoint => vec![s_count, n],
            Layout::PerPoint3 => vec![s_count, n, 3],
        };
        let start = data.len();
        data.extend_from_slice(&bytes);
        header.insert(
            name.into(),
            serde_json::json!({
                "dtype": dtype_name(dtype),
                "shape": shape,
                "data_offsets": [start, data.len()],
            }),
        );
    }
    let mut head = serde_json::to_vec(&serde_json::Value::Object(header)).map_err(|e| {
        DatasetError::Corrupt {
            file: path.to_path_buf(),
            message: format!("cannot serialise the header: {e}"),
        }
    })?;
    // The data section starts 8-byte aligned (header padded with spaces, as safetensors does).
    head.resize(head.len().next_multiple_of(8), b' ');
    let mut file = Vec::with_capacity(8 + head.len() + data.len());
    file.extend_from_slice(&(head.len() as u64).to_le_bytes());
    file.extend_from_slice(&head);
    file.extend_from_slice(&data);
    write_atomically(path, &file)
}

/// A checked tensor: its raw bytes.
struct Checked<'a> {
    data: &'a [u8],
}

fn read_f32(b: &[u8], i: usize) -> f32 {
    f32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]])
}

fn read_u32(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]])
}

fn read_vec3(b: &[u8], i: usize) -> [f32; 3] {
    [
        read_f32(b, 3 * i),
        read_f32(b, 3 * i + 1),
        read_f32(b, 3 * i + 2),
    ]
}

/// Read and check a shard (every rule of the module docs).
pub fn read_shard(path: &Path) -> Result<Vec<Sample>, DatasetError> {
    let file = path.to_path_buf();
    let bytes = fs::read(path).map_err(|source| DatasetError::Io {
        file: file.clone(),
        source,
    })?;
    let corrupt = |e: safetensors::SafeTensorError| DatasetError::Corrupt {
        file: file.clone(),
        message: e.to_string(),
    };
    let (_, metadata) = SafeTensors::read_metadata(&bytes).map_err(corrupt)?;
    let st = SafeTensors::deserialize(&bytes).map_err(corrupt)?;
    let meta = metadata.metadata();
    let get = |key: &str| meta.as_ref().and_then(|m| m.get(key)).cloned();
    let format = get("format");
    if format.as_deref() != Some(FORMAT_NAME) {
        return Err(DatasetError::BadMetadata {
            file,
            key: "format",
            found: format,
            expected: FORMAT_NAME.into(),
        });
    }
    match get("version") {
        Some(v) if v == FORMAT_VERSION.to_string() => {}
        Some(v) => {
            return Err(DatasetError::UnknownVersion {
                file,
                found: v,
                known: FORMAT_VERSION,
            });
        }
        None => {
            return Err(DatasetError::BadMetadata {
                file,
                key: "version",
                found: None,
                expected: FORMAT_VERSION.to_string(),
            });
        }
    }
    // S and N come from `points`; every other tensor must agree.
    let (mut s_count, mut n) = (0usize, 0usize);
    let mut checked: BTreeMap<&'static str, Checked<'_>> = BTreeMap::new();
    for (name, dtype, layout) in TENSORS {
        let view = st.tensor(name).map_err(|_| DatasetError::MissingTensor {
            file: file.clone(),
            tensor: name,
        })?;
        if view.dtype() != dtype {
            return Err(DatasetError::WrongDtype {
                file,
                tensor: name,
                expected: dtype_name(dtype).into(),
                found: format!("{:?}", view.dtype()),
            });
        }
        let shape = view.shape();
        let wrong_shape = || DatasetError::WrongShape {
            file: file.clone(),
            tensor: name,
            expected: layout.text(),
            found: shape.to_vec(),
        };
        let (s_here, n_here) = match (layout, shape) {
            (Layout::Scalar, [s]) => (*s, None),
            (Layout::Vec3, [s, 3]) => (*s, None),
            (Layout::PerPoint, [s, n]) => (*s, Some(*n)),
            (Layout::PerPoint3, [s, n, 3]) => (*s, Some(*n)),
            _ => return Err(wrong_shape()),
        };
        if name == "points" {
            s_count = s_here;
            n = n_here.unwrap_or(0);
            if n > MAX_POINTS {
                return Err(DatasetError::TooLarge {
                    file,
                    tensor: name,
                    dim: "N",
                    found: n,
                    max: MAX_POINTS,
                });
            }
            if s_count > 0 && n == 0 {
                return Err(DatasetError::WrongShape {
                    file,
                    tensor: name,
                    expected: "[S, N, 3] with N ≥ 1",
                    found: shape.to_vec(),
                });
            }
        } else {
            if s_here != s_count {
                return Err(DatasetError::Inconsistent {
                    file,
                    tensor: name,
                    dim: "S",
                    expected: s_count,
                    found: s_here,
                });
            }
            if let Some(n_here) = n_here
                && n_here != n
            {
                return Err(DatasetError::Inconsistent {
                    file,
                    tensor: name,
                    dim: "N",
                    expected: n,
                    found: n_here,
                });
            }
        }
        checked.insert(name, Checked { data: view.data() });
    }
    let t = |name: &str| checked[name].data;
    // S is bounded by the file's size (every sample has bytes in `joint_type`); still, refuse
    // rather than abort when the samples do not fit in memory.
    let mut samples = Vec::new();
    samples
        .try_reserve_exact(s_count)
        .map_err(|_| DatasetError::TooLarge {
            file: file.clone(),
            tensor: "points",
            dim: "S",
            found: s_count,
            max: isize::MAX as usize / std::mem::size_of::<Sample>(),
        })?;
    for k in 0..s_count {
        let per_point3 = |name: &str| (0..n).map(|i| read_vec3(t(name), k * n + i)).collect();
        let sample = Sample {
            points: per_point3("points"),
            mask: t("mask")[k * n..(k + 1) * n].to_vec(),
            flow: per_point3("flow"),
            projection: per_point3("projection"),
            joint_type: t("joint_type")[k],
            axis: read_vec3(t("axis"), k),
            origin: read_vec3(t("origin"), k),
            joint_fraction: read_f32(t("joint_fraction"), k),
            instance: read_u32(t("instance"), k),
            camera_position: read_vec3(t("camera_position"), k),
            num_valid: read_u32(t("num_valid"), k),
        };
        sample
            .validate()
            .map_err(|issue| DatasetError::from_issue(path, k, issue))?;
        samples.push(sample);
    }
    Ok(samples)
}

#[cfg(test)]
mod tests {
    use super::*;

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A valid sample of `n` points with `valid` distinct ones, part on every third point.
    fn sample(rng: &mut ChaCha8Rng, n: usize, valid: usize, instance: u32) -> Sample {
        let mut s = Sample {
            points: Vec::new(),
            mask: Vec::new(),
            flow: Vec::new(),
            projection: Vec::new(),
            joint_type: (instance % 2) as u8,
            axis: [0.0, 0.6, 0.8],
            origin: [rng.random(), rng.random(), rng.random()],
            joint_fraction: rng.random(),
            instance,
            camera_position: [0.35, 0.65, 1.6],
            num_valid: valid as u32,
        };
        for i in 0..valid {
            let on = i % 3 == 0;
            s.points
                .push([rng.random(), rng.random::<f32>() - 0.5, rng.random()]);
            s.mask.push(on as u8);
            let f = if on {
                [rng.random(), 0.1, -0.2]
            } else {
                [0.0; 3]
            };
            let r = if on {
                [0.3, rng.random(), 1e-7]
            } else {
                [0.0; 3]
            };
            s.flow.push(f);
            s.projection.push(r);
        }
        for i in valid..n {
            let j = i % valid;
            s.points.push(s.points[j]);
            s.mask.push(s.mask[j]);
            s.flow.push(s.flow[j]);
            s.projection.push(s.projection[j]);
        }
        s
    }

    fn samples() -> Vec<Sample> {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        vec![
            sample(&mut rng, 50, 50, 3),
            sample(&mut rng, 50, 17, 4),
            sample(&mut rng, 50, 1, 5),
        ]
    }

    struct Tmp(PathBuf);
    impl Tmp {
        fn new(tag: &str) -> Self {
            let p = std::env::temp_dir()
                .join(format!("flowprojnet-dataset-{tag}-{}", std::process::id()));
            let _ = fs::remove_dir_all(&p);
            fs::create_dir_all(&p).unwrap();
            Tmp(p)
        }
    }
    impl Drop for Tmp {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    /// Write a safetensors file with arbitrary tensors (through the reference writer) and this
    /// format's metadata unless `meta` overrides it.
    fn write_raw(
        path: &Path,
        tensors: &[(&str, Dtype, Vec<usize>, Vec<u8>)],
        meta: &[(&str, &str)],
    ) {
        let views: Vec<(String, safetensors::tensor::TensorView<'_>)> = tensors
            .iter()
            .map(|(n, d, s, b)| {
                (
                    n.to_string(),
                    safetensors::tensor::TensorView::new(*d, s.clone(), b).unwrap(),
                )
            })
            .collect();
        let info = meta
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        safetensors::serialize_to_file(views, Some(info), path).unwrap();
    }

    /// The tensors of `samples` as written by [`write_shard`], for editing.
    fn raw_tensors(samples: &[Sample]) -> Vec<RawTensor> {
        let (s, n) = (samples.len(), samples[0].num_points());
        TENSORS
            .iter()
            .map(|(name, dtype, layout)| {
                let shape = match layout {
                    Layout::Scalar => vec![s],
                    Layout::Vec3 => vec![s, 3],
                    Layout::PerPoint => vec![s, n],
                    Layout::PerPoint3 => vec![s, n, 3],
                };
                (*name, *dtype, shape, tensor_bytes(name, samples))
            })
            .collect()
    }

    /// A raw tensor: name, dtype, shape, bytes.
    type RawTensor = (&'static str, Dtype, Vec<usize>, Vec<u8>);

    const META: [(&str, &str); 2] = [("format", FORMAT_NAME), ("version", "1")];

    #[test]
    fn when_a_shard_is_written_and_read_expect_identical_samples_and_bytes() {
        let tmp = Tmp::new("roundtrip");
        let path = tmp.0.join("a.safetensors");
        let s = samples();
        write_shard(&path, &s).unwrap();
        assert_eq!(read_shard(&path).unwrap(), s);
        // Deterministic bytes, and a file the reference parser accepts with this metadata.
        let first = fs::read(&path).unwrap();
        write_shard(&path, &s).unwrap();
        assert_eq!(fs::read(&path).unwrap(), first);
        let (_, meta) = SafeTensors::read_metadata(&first).unwrap();
        let meta = meta.metadata().clone().unwrap();
        assert_eq!(meta["format"], FORMAT_NAME);
        assert_eq!(meta["version"], "1");
        // A file written by the reference writer reads the same.
        let other = tmp.0.join("b.safetensors");
        write_raw(&other, &raw_tensors(&s), &META);
        assert_eq!(read_shard(&other).unwrap(), s);
        // An empty shard is valid.
        write_shard(&path, &[]).unwrap();
        assert!(read_shard(&path).unwrap().is_empty());
        // No temporary files are left behind.
        assert_eq!(fs::read_dir(&tmp.0).unwrap().count(), 2);
    }

    #[test]
    fn when_an_index_is_written_and_read_expect_it_unchanged() {
        let tmp = Tmp::new("index");
        let index = DatasetIndex {
            version: FORMAT_VERSION,
            num_points: 1200,
            seed: u64::MAX,
            instances: vec![InstanceInfo {
                id: "microwave-0007".into(),
                category: "microwave".into(),
                split: "train".into(),
                joint_type: 0,
            }],
            shards: vec![
                ShardInfo {
                    file: "train/microwave-0007.safetensors".into(),
                    split: "train".into(),
                    samples: 98,
                },
                ShardInfo {
                    file: "test/oven-0001.safetensors".into(),
                    split: "test".into(),
                    samples: 100,
                },
            ],
            generator: serde_json::json!({"samples_per_instance": 100}),
        };
        write_index(&tmp.0, &index).unwrap();
        let back = read_index(&tmp.0).unwrap();
        assert_eq!(back, index);
        assert_eq!(back.samples_in("train"), 98);
        assert_eq!(back.shards_of("test").count(), 1);
        assert_eq!(back.instance("microwave-0007").unwrap().0, 0);
        assert_eq!(
            DatasetIndex::shard_path(&tmp.0, &back.shards[0]),
            tmp.0.join("train").join("microwave-0007.safetensors")
        );
        // Unknown version, broken JSON, missing file.
        let mut v2 = serde_json::to_value(&index).unwrap();
        v2["version"] = 2.into();
        fs::write(tmp.0.join(INDEX_FILE), v2.to_string()).unwrap();
        let e = read_index(&tmp.0).unwrap_err();
        assert!(matches!(e, DatasetError::UnknownVersion { .. }), "{e}");
        fs::write(tmp.0.join(INDEX_FILE), "{").unwrap();
        let e = read_index(&tmp.0).unwrap_err();
        assert!(e.to_string().contains("index.json"), "{e}");
        fs::remove_file(tmp.0.join(INDEX_FILE)).unwrap();
        assert!(matches!(
            read_index(&tmp.0).unwrap_err(),
            DatasetError::Io { .. }
        ));
    }

    /// Write `tensors` with `meta`, read it back and return the error (the message must name the
    /// file).
    fn read_err(
        tmp: &Tmp,
        tensors: &[(&str, Dtype, Vec<usize>, Vec<u8>)],
        meta: &[(&str, &str)],
    ) -> DatasetError {
        let path = tmp.0.join("bad.safetensors");
        write_raw(&path, tensors, meta);
        let e = read_shard(&path).unwrap_err();
        assert!(e.to_string().contains("bad.safetensors"), "{e}");
        e
    }

    #[test]
    fn when_a_shard_breaks_the_format_expect_an_error_naming_file_and_tensor() {
        let tmp = Tmp::new("errors");
        let good = raw_tensors(&samples());
        let edit = |name: &str, f: &dyn Fn(&mut RawTensor)| {
            let mut t = good.clone();
            f(t.iter_mut().find(|x| x.0 == name).unwrap());
            t
        };
        // Missing tensor.
        let t: Vec<_> = good.iter().filter(|x| x.0 != "flow").cloned().collect();
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(e, DatasetError::MissingTensor { tensor: "flow", .. }),
            "{e}"
        );
        // Wrong dtype.
        let t = edit("num_valid", &|x| x.1 = Dtype::I32);
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::WrongDtype {
                    tensor: "num_valid",
                    ..
                }
            ),
            "{e}"
        );
        // Wrong shape: rank and fixed dimension.
        let t = edit("axis", &|x| x.2 = vec![9]);
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(e, DatasetError::WrongShape { tensor: "axis", .. }),
            "{e}"
        );
        let t = edit("projection", &|x| x.2 = vec![3, 75, 2]);
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::WrongShape {
                    tensor: "projection",
                    ..
                }
            ),
            "{e}"
        );
        // Inconsistent S and N.
        let t = edit("joint_fraction", &|x| {
            x.2 = vec![2];
            x.3.truncate(8);
        });
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::Inconsistent {
                    tensor: "joint_fraction",
                    dim: "S",
                    expected: 3,
                    found: 2,
                    ..
                }
            ),
            "{e}"
        );
        let t = edit("mask", &|x| {
            x.2 = vec![3, 40];
            x.3.truncate(120);
        });
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::Inconsistent {
                    tensor: "mask",
                    dim: "N",
                    ..
                }
            ),
            "{e}"
        );
        // Non-finite value: sample 1, point 4, coordinate 2 of the flow.
        let t = edit("flow", &|x| {
            let at = ((50 + 4) * 3 + 2) * 4;
            x.3[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        });
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::NonFinite {
                    tensor: "flow",
                    sample: 1,
                    point: Some(4),
                    ..
                }
            ),
            "{e}"
        );
        let msg = e.to_string();
        assert!(msg.contains("'flow' sample 1 point 4"), "{msg}");
        let t = edit("origin", &|x| {
            x.3[24..28].copy_from_slice(&f32::INFINITY.to_le_bytes());
        });
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::NonFinite {
                    tensor: "origin",
                    sample: 2,
                    point: None,
                    ..
                }
            ),
            "{e}"
        );
        // Labels off the part, mask codes, padding, joint type.
        let t = edit("flow", &|x| {
            // Point 1 of sample 0 is off the part.
            x.3[12..16].copy_from_slice(&0.5f32.to_le_bytes());
        });
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::InvalidSample {
                    tensor: "flow",
                    sample: 0,
                    point: Some(1),
                    ..
                }
            ),
            "{e}"
        );
        let t = edit("mask", &|x| x.3[2] = 7);
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::InvalidSample {
                    tensor: "mask",
                    point: Some(2),
                    ..
                }
            ),
            "{e}"
        );
        let t = edit("points", &|x| {
            // Sample 1 has 17 valid points: point 20 is padding.
            let at = ((50 + 20) * 3) * 4;
            x.3[at..at + 4].copy_from_slice(&9.0f32.to_le_bytes());
        });
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::InvalidSample {
                    tensor: "points",
                    sample: 1,
                    point: Some(20),
                    ..
                }
            ),
            "{e}"
        );
        let t = edit("joint_type", &|x| x.3[0] = 2);
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::InvalidSample {
                    tensor: "joint_type",
                    ..
                }
            ),
            "{e}"
        );
        // Unknown version, foreign format, no metadata.
        let e = read_err(&tmp, &good, &[("format", FORMAT_NAME), ("version", "2")]);
        assert!(matches!(e, DatasetError::UnknownVersion { .. }), "{e}");
        let e = read_err(&tmp, &good, &[("format", "pytorch"), ("version", "1")]);
        assert!(
            matches!(e, DatasetError::BadMetadata { key: "format", .. }),
            "{e}"
        );
        let e = read_err(&tmp, &good, &[]);
        assert!(matches!(e, DatasetError::BadMetadata { .. }), "{e}");
        // Truncated and corrupt files.
        let path = tmp.0.join("trunc.safetensors");
        write_shard(&path, &samples()).unwrap();
        let bytes = fs::read(&path).unwrap();
        for cut in [0, 5, 100, bytes.len() - 1] {
            fs::write(&path, &bytes[..cut]).unwrap();
            let e = read_shard(&path).unwrap_err();
            assert!(matches!(e, DatasetError::Corrupt { .. }), "cut {cut}: {e}");
            assert!(e.to_string().contains("trunc.safetensors"), "{e}");
        }
        let mut garbage = bytes.clone();
        garbage[8..40].fill(b'#');
        fs::write(&path, &garbage).unwrap();
        assert!(matches!(
            read_shard(&path).unwrap_err(),
            DatasetError::Corrupt { .. }
        ));
        assert!(matches!(
            read_shard(&tmp.0.join("absent.safetensors")).unwrap_err(),
            DatasetError::Io { .. }
        ));
    }

    #[test]
    fn when_bad_samples_are_written_expect_an_error_and_no_file() {
        let tmp = Tmp::new("write-errors");
        let path = tmp.0.join("w.safetensors");
        let mut s = samples();
        s[2].projection[0][1] = f32::NAN;
        let e = write_shard(&path, &s).unwrap_err();
        assert!(
            matches!(
                e,
                DatasetError::NonFinite {
                    tensor: "projection",
                    sample: 2,
                    point: Some(0),
                    ..
                }
            ),
            "{e}"
        );
        let mut s = samples();
        s[1].points.pop();
        let e = write_shard(&path, &s).unwrap_err();
        assert!(
            matches!(e, DatasetError::MixedPointCounts { sample: 1, .. }),
            "{e}"
        );
        let mut s = samples();
        s[0].axis = [1.0, 1.0, 0.0];
        let e = write_shard(&path, &s).unwrap_err();
        assert!(
            matches!(e, DatasetError::InvalidSample { tensor: "axis", .. }),
            "{e}"
        );
        let mut s = samples();
        s[0].num_valid = 51;
        let e = write_shard(&path, &s).unwrap_err();
        assert!(
            matches!(
                e,
                DatasetError::InvalidSample {
                    tensor: "num_valid",
                    ..
                }
            ),
            "{e}"
        );
        assert!(!path.exists());
        assert_eq!(fs::read_dir(&tmp.0).unwrap().count(), 0);
    }

    #[test]
    fn when_a_shard_claims_more_points_than_the_bound_expect_too_large_error() {
        let tmp = Tmp::new("too-large");
        let n = MAX_POINTS + 1;
        let t: Vec<RawTensor> = TENSORS
            .iter()
            .map(|(name, dtype, layout)| {
                let shape = match layout {
                    Layout::Scalar => vec![1],
                    Layout::Vec3 => vec![1, 3],
                    Layout::PerPoint => vec![1, n],
                    Layout::PerPoint3 => vec![1, n, 3],
                };
                let bytes =
                    shape.iter().product::<usize>() * if *dtype == Dtype::U8 { 1 } else { 4 };
                (*name, *dtype, shape, vec![0u8; bytes])
            })
            .collect();
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::TooLarge {
                    tensor: "points",
                    dim: "N",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("65536"), "{e}");
    }

    #[test]
    fn when_a_shard_has_samples_of_zero_points_expect_wrong_shape_error() {
        let tmp = Tmp::new("zero-points");
        let t: Vec<RawTensor> = TENSORS
            .iter()
            .map(|(name, dtype, layout)| {
                let (shape, bytes) = match layout {
                    Layout::Scalar => (vec![2], 2 * if *dtype == Dtype::U8 { 1 } else { 4 }),
                    Layout::Vec3 => (vec![2, 3], 24),
                    Layout::PerPoint => (vec![2, 0], 0),
                    Layout::PerPoint3 => (vec![2, 0, 3], 0),
                };
                (*name, *dtype, shape, vec![0u8; bytes])
            })
            .collect();
        let e = read_err(&tmp, &t, &META);
        assert!(
            matches!(
                e,
                DatasetError::WrongShape {
                    tensor: "points",
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn when_an_index_claims_too_many_points_expect_error_naming_file_and_field() {
        let tmp = Tmp::new("index-points");
        for n in [0u64, 1_000_000_000_000] {
            let index = serde_json::json!({
                "version": FORMAT_VERSION, "num_points": n, "seed": 1,
                "instances": [], "shards": [], "generator": null,
            });
            fs::write(tmp.0.join(INDEX_FILE), index.to_string()).unwrap();
            let e = read_index(&tmp.0).unwrap_err();
            let msg = e.to_string();
            assert!(matches!(e, DatasetError::Index { .. }), "{msg}");
            assert!(
                msg.contains("index.json") && msg.contains("num_points"),
                "{msg}"
            );
        }
    }
}
