//! FlowProjNet training-data generation: benchmark instances observed by the twin's depth camera
//! from randomised joint configurations and camera poses, written as the shards and index of
//! [`flowbot_flowprojnet::dataset`].
//!
//! * Splits: `train` = the training instances of the 11 training categories, `val` = their novel
//!   test instances, `test` = the 10 held-out categories.
//! * One shard per instance, `DIR/<split>/<id>.safetensors`. Each instance's scene is compiled
//!   once; every sample then sets the target part to a uniform opening fraction in [0, 1), each
//!   other movable part closed or (with probability [`GeneratorSettings::other_part_probability`])
//!   a little open, moves the camera around the default view ([`view::ViewJitter`]) and takes one
//!   observation (robot at its start pose: its points are dropped, its occlusion is kept). With
//!   probability [`GeneratorSettings::hold_probability`] the arm instead holds the target part's
//!   handle, as in the closed loop's replanning observations: the contact the controller selects
//!   from the exact flow, the grasp pose solved in IK, the fingers closed on the bar.
//! * Every random choice of sample k of instance `id` comes from its own generator seeded with
//!   [`sample_seed`]`(seed, id, k)`, so a shard depends only on the settings and the instance:
//!   the same settings give the same bytes, whatever the thread count or the order of work.
//! * Resumable: a shard that exists and reads back valid (points per sample, instance) is kept;
//!   `index.json` is rewritten atomically after every shard and at the end. A folder whose index
//!   was written with other settings is refused.

pub mod convert;
pub mod view;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

pub use flowbot_flowprojnet::dataset as format;

use flowbot_flowprojnet::dataset::{
    DatasetError, DatasetIndex, FORMAT_VERSION, InstanceInfo, JOINT_PRISMATIC, JOINT_REVOLUTE,
    SHARD_EXTENSION, Sample, ShardInfo,
};
use flowbot_objects::JointType;
use flowbot_objects::benchmark::{self, Category, Split};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use flowbot_controller::ik::{IkConfig, IkSolver};
use flowbot_controller::planning::contact::{ContactConfig, select_contact_with_hint};

use crate::camera::CameraRays;
use crate::config::SceneConfig;
use crate::drive::ARM_DOF;
use crate::error::TwinError;
use crate::twin::Twin;
use convert::{SkipReason, observation_to_sample};
use view::{CameraPose, ViewJitter};

/// A split of the dataset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DatasetSplit {
    /// Training instances of the training categories.
    Train,
    /// Novel (test) instances of the training categories.
    Val,
    /// Instances of the held-out categories.
    Test,
}

impl DatasetSplit {
    /// Every split.
    pub const ALL: [DatasetSplit; 3] = [DatasetSplit::Train, DatasetSplit::Val, DatasetSplit::Test];

    /// Text form (`train`, `val`, `test`): the folder name and the index's split names.
    pub fn name(self) -> &'static str {
        match self {
            DatasetSplit::Train => "train",
            DatasetSplit::Val => "val",
            DatasetSplit::Test => "test",
        }
    }

    /// Parse the text form.
    pub fn from_name(s: &str) -> Option<DatasetSplit> {
        DatasetSplit::ALL.into_iter().find(|x| x.name() == s)
    }

    /// The dataset split of a benchmark split.
    pub fn of(split: Split) -> DatasetSplit {
        match split {
            Split::Train => DatasetSplit::Train,
            Split::TestInstance => DatasetSplit::Val,
            Split::TestCategory => DatasetSplit::Test,
        }
    }
}

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratorSettings {
    /// Samples attempted per instance (skipped ones are not replaced).
    pub samples_per_instance: usize,
    /// Points per sample N.
    pub num_points: usize,
    /// Seed of every random choice.
    pub seed: u64,
    /// Splits to generate.
    pub splits: Vec<DatasetSplit>,
    /// At most this many instances per split, taken round-robin over its categories (None: all).
    pub limit_instances: Option<usize>,
    /// Worker threads, one twin each (0: one per available core).
    pub threads: usize,
    /// A sample needs at least this many distinct points on the target part.
    pub min_part_points: usize,
    /// Camera-pose randomisation.
    pub view: ViewJitter,
    /// Probability that a movable part other than the target is drawn open rather than closed.
    pub other_part_probability: f64,
    /// Largest opening fraction of such a part.
    pub other_part_max_fraction: f64,
    /// Probability that the arm holds the target part's handle (the grasp the controller selects
    /// from the exact flow, solved in IK) instead of standing at its start pose, as it does in
    /// every replanning observation of the closed loop.
    pub hold_probability: f64,
    /// Instances of each training variant (`benchmark::VARIANTS`: further shapes of training
    /// categories that the benchmark's episodes never use) added to the training split, after
    /// the benchmark's instances in the instance table (0: the benchmark's instances only).
    pub variant_instances: usize,
    /// Which training variants `variant_instances` applies to, by id prefix
    /// (`kettle+bail`); empty: all of them. The table keeps the order of `benchmark::VARIANTS`.
    pub variants: Vec<String>,
}

impl Default for GeneratorSettings {
    fn default() -> Self {
        GeneratorSettings {
            samples_per_instance: 100,
            num_points: 1200,
            seed: 0,
            splits: DatasetSplit::ALL.to_vec(),
            limit_instances: None,
            threads: 0,
            min_part_points: 20,
            view: ViewJitter::default(),
            other_part_probability: 0.5,
            other_part_max_fraction: 0.3,
            hold_probability: 0.5,
            variant_instances: 0,
            variants: Vec::new(),
        }
    }
}

/// The settings that determine a shard's content (stored in the index; a resumed run must match).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ContentSettings {
    samples_per_instance: usize,
    min_part_points: usize,
    view: ViewJitter,
    other_part_probability: f64,
    other_part_max_fraction: f64,
    /// Absent in indexes written before the option existed: 0, the arm at its start pose.
    #[serde(default)]
    hold_probability: f64,
}

impl GeneratorSettings {
    fn content(&self) -> ContentSettings {
        ContentSettings {
            samples_per_instance: self.samples_per_instance,
            min_part_points: self.min_part_points,
            view: self.view,
            other_part_probability: self.other_part_probability,
            other_part_max_fraction: self.other_part_max_fraction,
            hold_probability: self.hold_probability,
        }
    }

    fn check(&self) -> Result<(), GenerateError> {
        let bad = |field: &'static str, reason: &str| {
            Err(GenerateError::Settings {
                field,
                reason: reason.into(),
            })
        };
        if self.samples_per_instance == 0 {
            return bad("samples_per_instance", "must be at least 1");
        }
        if self.num_points == 0 {
            return bad("num_points", "must be at least 1");
        }
        if self.splits.is_empty() {
            return bad("splits", "name at least one of train, val, test");
        }
        if !(0.0..=1.0).contains(&self.other_part_probability) {
            return bad("other_part_probability", "must be within [0, 1]");
        }
        if !(0.0..=1.0).contains(&self.other_part_max_fraction) {
            return bad("other_part_max_fraction", "must be within [0, 1]");
        }
        if !(0.0..=1.0).contains(&self.hold_probability) {
            return bad("hold_probability", "must be within [0, 1]");
        }
        for (i, name) in self.variants.iter().enumerate() {
            if benchmark::variant_by_prefix(name).is_none() {
                let known: Vec<String> = benchmark::VARIANTS.iter().map(|v| v.prefix()).collect();
                return bad(
                    "variants",
                    &format!(
                        "unknown training variant '{name}' (known: {})",
                        known.join(", ")
                    ),
                );
            }
            if self.variants[..i].contains(name) {
                return bad("variants", &format!("'{name}' is named twice"));
            }
        }
        if self.variant_instances > benchmark::MAX_VARIANT_INSTANCES {
            return bad(
                "variant_instances",
                &format!("at most {}", benchmark::MAX_VARIANT_INSTANCES),
            );
        }
        let v = &self.view;
        let ranges = [
            v.azimuth_deg,
            v.elevation_deg,
            v.distance_fraction,
            v.look_at_m,
        ];
        if ranges.iter().any(|x| !x.is_finite() || *x < 0.0) || v.distance_fraction >= 1.0 {
            return bad(
                "view",
                "ranges must be finite and ≥ 0, distance_fraction < 1",
            );
        }
        Ok(())
    }
}

/// Errors of dataset generation.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// A setting is out of range.
    #[error("dataset setting '{field}': {reason}")]
    Settings {
        /// The setting.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// The folder holds a dataset generated with other settings.
    #[error(
        "{dir}: its index.json was generated with {field} = {existing}, this run asks for {requested}; use another folder or remove it"
    )]
    Mismatch {
        /// The dataset folder.
        dir: PathBuf,
        /// The differing setting.
        field: &'static str,
        /// Value in the existing index.
        existing: String,
        /// Value of this run.
        requested: String,
    },
    /// Reading or writing the format failed.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// A folder cannot be created or a file's size read.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The worker pool cannot be started.
    #[error("worker threads: {0}")]
    Threads(String),
}

/// An instance to generate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlannedInstance {
    /// Instance id.
    pub id: String,
    /// Its category name.
    pub category: String,
    /// Its dataset split.
    pub split: DatasetSplit,
    /// Its position in [`DatasetIndex::instances`] (the whole benchmark, in benchmark order).
    pub index: u32,
}

impl PlannedInstance {
    /// Shard path relative to the dataset folder (`/`-separated).
    pub fn shard_file(&self) -> String {
        format!("{}/{}.{SHARD_EXTENSION}", self.split.name(), self.id)
    }
}

/// Every benchmark instance with its category, dataset split and target joint type, in benchmark
/// order: the instance table of every index ([`Sample::instance`] indexes it).
pub fn instance_table() -> Vec<InstanceInfo> {
    instance_table_with(0)
}

/// [`instance_table`] followed by the first `variant_instances` instances of every training
/// variant (training split), variant by variant: the benchmark's instances keep their positions.
pub fn instance_table_with(variant_instances: usize) -> Vec<InstanceInfo> {
    instance_table_of(variant_instances, &[])
}

/// As [`instance_table_with`], for the training variants named by id prefix in `variants` (empty:
/// all; unknown names are skipped, [`GeneratorSettings`] refuses them).
pub fn instance_table_of(variant_instances: usize, variants: &[String]) -> Vec<InstanceInfo> {
    benchmark::manifest()
        .into_iter()
        .chain(benchmark::variant_manifest_of(variant_instances, variants))
        .map(|e| InstanceInfo {
            category: e.category.name().into(),
            split: DatasetSplit::of(e.split).name().into(),
            joint_type: match e.joint_type {
                JointType::Revolute => JOINT_REVOLUTE,
                JointType::Prismatic => JOINT_PRISMATIC,
            },
            id: e.id,
        })
        .collect()
}

/// The instances the settings select: per split in benchmark order, or with
/// `limit_instances` the first instances of each category in turn.
pub fn plan(settings: &GeneratorSettings, table: &[InstanceInfo]) -> Vec<PlannedInstance> {
    let mut out = Vec::new();
    for split in DatasetSplit::ALL {
        if !settings.splits.contains(&split) {
            continue;
        }
        let mut per_category: Vec<Vec<PlannedInstance>> = Vec::new();
        for c in Category::ALL {
            let items: Vec<PlannedInstance> = table
                .iter()
                .enumerate()
                .filter(|(_, i)| i.split == split.name() && i.category == c.name())
                .map(|(k, i)| PlannedInstance {
                    id: i.id.clone(),
                    category: i.category.clone(),
                    split,
                    index: k as u32,
                })
                .collect();
            if !items.is_empty() {
                per_category.push(items);
            }
        }
        match settings.limit_instances {
            None => out.extend(per_category.into_iter().flatten()),
            Some(limit) => {
                let mut picked = Vec::new();
                let mut round = 0;
                while picked.len() < limit && per_category.iter().any(|c| c.len() > round) {
                    for c in &per_category {
                        if picked.len() < limit
                            && let Some(i) = c.get(round)
                        {
                            picked.push(i.clone());
                        }
                    }
                    round += 1;
                }
                // Benchmark order inside the split.
                picked.sort_by_key(|p| p.index);
                out.extend(picked);
            }
        }
    }
    out
}

/// Seed of sample `k` of instance `id` (FNV-1a of the id, mixed with the dataset seed and the
/// sample index through SplitMix64).
pub fn sample_seed(seed: u64, id: &str, k: usize) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in id.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    splitmix64(splitmix64(seed ^ splitmix64(h)) ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The samples of one instance and what was dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceSamples {
    /// The kept samples, in sample-index order.
    pub samples: Vec<Sample>,
    /// Samples whose target part showed too few points.
    pub skipped_few_points: usize,
    /// Samples whose observation failed (the error is logged).
    pub failed: usize,
    /// Samples drawn with the arm holding the handle.
    pub held: usize,
    /// Of those, samples where no grasp or no IK solution was found (observed with the arm at its
    /// start pose instead).
    pub hold_failed: usize,
    /// Scene compilation time [s].
    pub build_s: f64,
    /// Time spent in observations [s].
    pub observe_s: f64,
}

/// Generate the samples of one instance (one twin, compiled once). `on_sample` is called after
/// every attempted sample.
pub fn instance_samples(
    instance: &PlannedInstance,
    settings: &GeneratorSettings,
    on_sample: &(dyn Fn() + Sync),
) -> Result<InstanceSamples, TwinError> {
    let t0 = Instant::now();
    let mut cfg = SceneConfig::for_instance(&instance.id)?;
    cfg.observation.num_points = settings.num_points;
    cfg.observation.raycast_threads = 1;
    cfg.observation.include_robot = false;
    cfg.observation.include_background = false;
    cfg.observation.seed = sample_seed(settings.seed, &instance.id, usize::MAX);
    let mut twin = Twin::new(&cfg)?;
    let build_s = t0.elapsed().as_secs_f64();
    let rays = CameraRays::new(&cfg.camera);
    let base = CameraPose::of(&cfg.camera);
    let target = twin.target_part();
    let parts = twin.parts().len();
    let q_start = twin.arm_qpos();
    let fingers_start_m = twin.joint_qpos(flowbot_robots::sawyer::FINGER_JOINTS[0])?;
    let robot = twin.robot();
    let mut ik = IkSolver::new(
        robot.chain.clone(),
        &robot.limits,
        q_start,
        IkConfig::default(),
    );
    let mut out = InstanceSamples {
        samples: Vec::with_capacity(settings.samples_per_instance),
        skipped_few_points: 0,
        failed: 0,
        held: 0,
        hold_failed: 0,
        build_s,
        observe_s: 0.0,
    };
    let t1 = Instant::now();
    for k in 0..settings.samples_per_instance {
        let mut rng = ChaCha8Rng::seed_from_u64(sample_seed(settings.seed, &instance.id, k));
        let fraction: f64 = rng.random();
        let mut openings = vec![0.0; parts];
        for (j, o) in openings.iter_mut().enumerate() {
            // Two draws per part whatever it is, so a part's draws do not depend on the others.
            let (open, amount): (f64, f64) = (rng.random(), rng.random());
            *o = if j == target {
                fraction
            } else if open < settings.other_part_probability {
                amount * settings.other_part_max_fraction
            } else {
                0.0
            };
        }
        let pose = settings.view.draw(&base, &mut rng);
        let hold = rng.random::<f64>() < settings.hold_probability;
        let observed = observe_at(&mut twin, &rays, &openings, &pose).and_then(|obs| {
            if !hold {
                return Ok(obs);
            }
            out.held += 1;
            match hold_handle(&mut twin, &mut ik, &obs, &q_start) {
                Ok(true) => {
                    let held = twin.observe_with(&rays);
                    twin.set_arm_qpos(&q_start)?;
                    set_fingers(&mut twin, fingers_start_m)?;
                    held
                }
                Ok(false) => {
                    out.hold_failed += 1;
                    Ok(obs)
                }
                Err(e) => Err(e),
            }
        });
        match observed {
            Ok(obs) => match observation_to_sample(
                &obs,
                settings.num_points,
                fraction,
                instance.index,
                settings.min_part_points,
            ) {
                Ok(s) => out.samples.push(s),
                Err(SkipReason::FewPartPoints { seen }) => {
                    tracing::debug!(
                        id = %instance.id,
                        sample = k,
                        seen,
                        "skipped: too few points on the target part"
                    );
                    out.skipped_few_points += 1;
                }
            },
            Err(e) => {
                tracing::warn!(id = %instance.id, sample = k, error = %e, "observation failed");
                out.failed += 1;
            }
        }
        on_sample();
    }
    out.observe_s = t1.elapsed().as_secs_f64();
    Ok(out)
}

/// Finger joint value around a handle bar (8–11 mm radius) [m].
const FINGERS_ON_HANDLE_M: f64 = 0.011;

fn set_fingers(twin: &mut Twin, value_m: f64) -> Result<(), TwinError> {
    for joint in flowbot_robots::sawyer::FINGER_JOINTS {
        twin.set_joint_qpos(joint, value_m)?;
    }
    Ok(())
}

/// Put the arm where the controller would grasp the target part in `obs`: the contact selected
/// from the exact flow, the grasp pose solved in IK from the start pose and the robot's named
/// poses. Returns false (arm unchanged) when there is no contact or no IK solution.
fn hold_handle(
    twin: &mut Twin,
    ik: &mut IkSolver,
    obs: &crate::Observation,
    q_start: &[f64; ARM_DOF],
) -> Result<bool, TwinError> {
    let reference = twin
        .robot()
        .chain
        .forward(q_start)
        .map(|x| x.rotation.to_rotation_matrix())
        .unwrap_or_else(|_| nalgebra::Rotation3::identity());
    // As the controller does: a revolute part's hinge direction is the fallback bar direction.
    let hinge = nalgebra::Vector3::from(obs.axis.axis);
    let bar_hint = (obs.axis.joint_type == JointType::Revolute).then_some(&hinge);
    let Ok(grasp) = select_contact_with_hint(
        &obs.points,
        &obs.labels.flow,
        &obs.mask,
        &nalgebra::Vector3::from(obs.camera_position),
        &reference,
        &ContactConfig::default(),
        bar_hint,
    ) else {
        return Ok(false);
    };
    let target = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::from(grasp.grasp_point),
        nalgebra::UnitQuaternion::from_rotation_matrix(&grasp.rotation()),
    );
    let mut seeds = vec![*q_start];
    seeds.extend(
        twin.robot()
            .poses
            .values()
            .filter_map(|p| <[f64; ARM_DOF]>::try_from(p.as_slice()).ok()),
    );
    let Ok(q) = ik.solve_from_seeds(&target, &seeds) else {
        return Ok(false);
    };
    twin.set_arm_qpos(&q)?;
    set_fingers(twin, FINGERS_ON_HANDLE_M)?;
    Ok(true)
}

/// Set every part's opening fraction and the camera pose, then observe.
fn observe_at(
    twin: &mut Twin,
    rays: &CameraRays,
    openings: &[f64],
    pose: &CameraPose,
) -> Result<crate::Observation, TwinError> {
    for (j, o) in openings.iter().enumerate() {
        twin.set_part_opening(j, *o)?;
    }
    pose.apply(twin);
    twin.observe_with(rays)
}

/// Per-instance statistics kept in the index (`generator.instances`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct InstanceStats {
    /// Samples written.
    pub samples: usize,
    /// Samples skipped: too few points on the target part.
    pub skipped_few_points: usize,
    /// Samples whose observation failed.
    pub failed: usize,
    /// Samples drawn with the arm holding the handle (absent in older indexes: 0).
    #[serde(default)]
    pub held: usize,
    /// Of those, samples observed with the arm at its start pose instead (no grasp or no IK
    /// solution).
    #[serde(default)]
    pub hold_failed: usize,
}

/// What happened to one planned instance.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceOutcome {
    /// The instance.
    pub instance: PlannedInstance,
    /// Its statistics (from the index for a kept shard).
    pub stats: InstanceStats,
    /// The shard existed and was kept.
    pub resumed: bool,
    /// The shard's size [bytes].
    pub bytes: u64,
    /// Scene compilation and observation time [s] (0 for a kept shard).
    pub work_s: f64,
    /// Why the instance has no shard (its scene or its shard failed).
    pub error: Option<String>,
}

/// The result of [`generate`].
#[derive(Debug, Clone, PartialEq)]
pub struct GenerationReport {
    /// One entry per planned instance, in plan order.
    pub instances: Vec<InstanceOutcome>,
    /// Wall time [s].
    pub wall_s: f64,
    /// Size of every shard listed in the index plus the index [bytes].
    pub bytes_on_disk: u64,
}

impl GenerationReport {
    /// Instances that failed.
    pub fn failures(&self) -> impl Iterator<Item = &InstanceOutcome> {
        self.instances.iter().filter(|o| o.error.is_some())
    }

    /// Totals per (split, category): instances, samples, skipped, failed.
    pub fn by_category(&self) -> BTreeMap<(DatasetSplit, String), (usize, InstanceStats)> {
        let mut m: BTreeMap<(DatasetSplit, String), (usize, InstanceStats)> = BTreeMap::new();
        for o in &self.instances {
            let e = m
                .entry((o.instance.split, o.instance.category.clone()))
                .or_default();
            e.0 += 1;
            e.1.samples += o.stats.samples;
            e.1.skipped_few_points += o.stats.skipped_few_points;
            e.1.failed += o.stats.failed;
            e.1.held += o.stats.held;
            e.1.hold_failed += o.stats.hold_failed;
        }
        m
    }

    /// Samples generated in this run (not kept from an earlier one), and the time the workers
    /// spent on them [s].
    pub fn fresh_samples(&self) -> (usize, f64) {
        self.instances
            .iter()
            .filter(|o| !o.resumed && o.error.is_none())
            .fold((0, 0.0), |(n, t), o| {
                (
                    n + o.stats.samples + o.stats.skipped_few_points + o.stats.failed,
                    t + o.work_s,
                )
            })
    }
}

/// The index being assembled: shards by file, statistics by instance id.
struct IndexState {
    dir: PathBuf,
    base: DatasetIndex,
    shards: BTreeMap<String, ShardInfo>,
    stats: BTreeMap<String, InstanceStats>,
}

impl IndexState {
    fn index(&self) -> DatasetIndex {
        let mut index = self.base.clone();
        index.shards = self.shards.values().cloned().collect();
        index.generator["instances"] =
            serde_json::to_value(&self.stats).unwrap_or(serde_json::Value::Null);
        index
    }

    fn record(&mut self, inst: &PlannedInstance, stats: InstanceStats) -> Result<(), DatasetError> {
        self.shards.insert(
            inst.shard_file(),
            ShardInfo {
                file: inst.shard_file(),
                split: inst.split.name().into(),
                samples: stats.samples,
            },
        );
        self.stats.insert(inst.id.clone(), stats);
        format::write_index(&self.dir, &self.index())
    }
}

/// An existing shard is kept when it reads back valid, with N points per sample and the planned
/// instance in every sample.
fn existing_shard(path: &Path, inst: &PlannedInstance, num_points: usize) -> Option<usize> {
    if !path.exists() {
        return None;
    }
    match format::read_shard(path) {
        Ok(s)
            if s.iter()
                .all(|x| x.num_points() == num_points && x.instance == inst.index) =>
        {
            Some(s.len())
        }
        Ok(_) => {
            tracing::warn!(file = %path.display(), "shard does not match the settings; regenerating");
            None
        }
        Err(e) => {
            tracing::warn!(error = %e, "unreadable shard; regenerating");
            None
        }
    }
}

fn file_size(path: &Path) -> u64 {
    std::fs::metadata(path).map_or(0, |m| m.len())
}

/// Generate (or complete) the dataset in `dir`. `on_samples(n)` reports progress: `n` more
/// samples attempted (a kept shard counts as `samples_per_instance`). Instances whose scene fails
/// are reported in [`InstanceOutcome::error`] and left out of the index; the others are written.
pub fn generate(
    dir: &Path,
    settings: &GeneratorSettings,
    on_samples: &(dyn Fn(u64) + Sync),
) -> Result<GenerationReport, GenerateError> {
    let t0 = Instant::now();
    settings.check()?;
    let table = instance_table_of(settings.variant_instances, &settings.variants);
    let planned = plan(settings, &table);
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| GenerateError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    for split in &settings.splits {
        let d = dir.join(split.name());
        std::fs::create_dir_all(&d).map_err(io(&d))?;
    }
    let content = serde_json::to_value(settings.content()).unwrap_or(serde_json::Value::Null);
    let mut shards = BTreeMap::new();
    let mut stats: BTreeMap<String, InstanceStats> = BTreeMap::new();
    if dir.join(format::INDEX_FILE).exists() {
        let old = format::read_index(dir)?;
        let mismatch = |field: &'static str, existing: String, requested: String| {
            Err(GenerateError::Mismatch {
                dir: dir.to_path_buf(),
                field,
                existing,
                requested,
            })
        };
        if old.num_points != settings.num_points {
            return mismatch(
                "num_points",
                old.num_points.to_string(),
                settings.num_points.to_string(),
            );
        }
        if old.seed != settings.seed {
            return mismatch("seed", old.seed.to_string(), settings.seed.to_string());
        }
        if old.generator.get("settings") != Some(&content) {
            return mismatch(
                "generator settings",
                old.generator
                    .get("settings")
                    .map_or_else(|| "none".into(), |v| v.to_string()),
                content.to_string(),
            );
        }
        // A table that grew at its end (more variant instances) keeps every earlier position.
        if old.instances.len() > table.len() || old.instances[..] != table[..old.instances.len()] {
            return mismatch(
                "instance table",
                format!("{} instances", old.instances.len()),
                format!("{} instances", table.len()),
            );
        }
        if let Some(m) = old.generator.get("instances") {
            stats = serde_json::from_value(m.clone()).unwrap_or_default();
        }
        // Shards of instances outside this run's plan stay listed while their files exist.
        for s in old.shards {
            if DatasetIndex::shard_path(dir, &s).exists() {
                shards.insert(s.file.clone(), s);
            }
        }
    }
    let base = DatasetIndex {
        version: FORMAT_VERSION,
        num_points: settings.num_points,
        seed: settings.seed,
        instances: table,
        shards: Vec::new(),
        generator: serde_json::json!({
            "name": "flowbot dataset",
            "settings": content,
            "camera": SceneConfig::default().camera,
        }),
    };
    // Planned shards are listed only once they are known to be valid.
    for p in &planned {
        shards.remove(&p.shard_file());
    }
    let state = Mutex::new(IndexState {
        dir: dir.to_path_buf(),
        base,
        shards,
        stats,
    });
    let lock = || state.lock().unwrap_or_else(|e| e.into_inner());
    let threads = match settings.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| GenerateError::Threads(e.to_string()))?;
    let per_instance = settings.samples_per_instance as u64;
    let work = |inst: &PlannedInstance| -> Result<InstanceOutcome, GenerateError> {
        let path = dir
            .join(inst.split.name())
            .join(format!("{}.{SHARD_EXTENSION}", inst.id));
        let mut outcome = InstanceOutcome {
            instance: inst.clone(),
            stats: InstanceStats::default(),
            resumed: false,
            bytes: 0,
            work_s: 0.0,
            error: None,
        };
        if let Some(n) = existing_shard(&path, inst, settings.num_points) {
            let mut st = lock();
            let mut s = st.stats.get(&inst.id).copied().unwrap_or_default();
            s.samples = n;
            st.record(inst, s)?;
            drop(st);
            outcome.stats = s;
            outcome.resumed = true;
            outcome.bytes = file_size(&path);
            on_samples(per_instance);
            return Ok(outcome);
        }
        let on_sample = || on_samples(1);
        match instance_samples(inst, settings, &on_sample) {
            Ok(r) => {
                format::write_shard(&path, &r.samples)?;
                outcome.stats = InstanceStats {
                    samples: r.samples.len(),
                    skipped_few_points: r.skipped_few_points,
                    failed: r.failed,
                    held: r.held,
                    hold_failed: r.hold_failed,
                };
                outcome.bytes = file_size(&path);
                outcome.work_s = r.build_s + r.observe_s;
                lock().record(inst, outcome.stats)?;
                tracing::info!(id = %inst.id, samples = r.samples.len(), "shard written");
            }
            Err(e) => {
                tracing::warn!(id = %inst.id, error = %e, "instance failed");
                outcome.error = Some(e.to_string());
                on_samples(per_instance);
            }
        }
        Ok(outcome)
    };
    let outcomes: Vec<Result<InstanceOutcome, GenerateError>> =
        pool.install(|| planned.par_iter().with_max_len(1).map(work).collect());
    let instances = outcomes.into_iter().collect::<Result<Vec<_>, _>>()?;
    let st = lock();
    let index = st.index();
    format::write_index(dir, &index)?;
    let bytes_on_disk = index
        .shards
        .iter()
        .map(|s| file_size(&DatasetIndex::shard_path(dir, s)))
        .sum::<u64>()
        + file_size(&dir.join(format::INDEX_FILE));
    Ok(GenerationReport {
        instances,
        wall_s: t0.elapsed().as_secs_f64(),
        bytes_on_disk,
    })
}
