//! The procedural benchmark: 21 categories shaped like the paper's PartNet-Mobility split — 11
//! training categories whose instances are split into train and test, and 10 categories held out
//! entirely — with stable instance ids (`microwave-0007`), fixed seeds and a manifest.
//!
//! Every instance is placed in front of the robot: the target part's handle goes to a point the
//! Sawyer reaches for that kind of motion (see [`placement`]), with a seeded jitter.

use serde::{Deserialize, Serialize};

use crate::builder::finish;
use crate::families::{self, Generated, Generator, Motion, Rng};
use crate::model::{JointType, ObjectModel, Pose};

/// Train instances per training category.
pub const TRAIN_PER_CATEGORY: usize = 24;
/// Test instances per training category (novel instances of a seen category).
pub const TEST_PER_TRAIN_CATEGORY: usize = 8;
/// Instances per held-out category.
pub const PER_HELD_OUT_CATEGORY: usize = 20;
/// Most instances of one training variant ([`VARIANTS`]).
pub const MAX_VARIANT_INSTANCES: usize = 100;

/// A further shape of a training category, for the training data only: the benchmark's episodes
/// never use it. Its instances have ids `{category}+{variant}-{index:04}`
/// (`storage_furniture+flap-0003`), their own seeds, and the training split.
#[derive(Debug, Clone, Copy)]
pub struct Variant {
    /// The training category it belongs to.
    pub category: Category,
    /// Its name in ids.
    pub name: &'static str,
    generator: Generator,
}

impl Variant {
    /// Id prefix, `{category}+{variant}`.
    pub fn prefix(&self) -> String {
        format!("{}+{}", self.category.name(), self.name)
    }
}

/// The training variants: motions that the training categories' benchmark instances lack.
pub const VARIANTS: [Variant; 5] = [
    Variant {
        category: Category::StorageFurniture,
        name: "flap",
        generator: families::storage_furniture::generate_flap,
    },
    Variant {
        category: Category::Kettle,
        name: "lift",
        generator: families::kettle::generate_lift,
    },
    Variant {
        category: Category::Kettle,
        name: "bail",
        generator: families::kettle::generate_bail,
    },
    Variant {
        category: Category::Laptop,
        name: "compact",
        generator: families::laptop::generate_compact,
    },
    Variant {
        category: Category::TrashCan,
        name: "lift",
        generator: families::trash_can::generate_lift,
    },
];

/// The 21 categories.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Category {
    /// Stapler (training).
    Stapler,
    /// Trash can (training).
    TrashCan,
    /// Storage furniture (training).
    StorageFurniture,
    /// Window (training).
    Window,
    /// Toilet (training).
    Toilet,
    /// Laptop (training).
    Laptop,
    /// Kettle (training).
    Kettle,
    /// Switch (training).
    Switch,
    /// Refrigerator (training).
    Refrigerator,
    /// Folding chair (training).
    FoldingChair,
    /// Microwave (training).
    Microwave,
    /// Bucket (held out).
    Bucket,
    /// Safe (held out).
    Safe,
    /// Phone (held out).
    Phone,
    /// Kitchen pot (held out).
    KitchenPot,
    /// Box (held out).
    Box,
    /// Table (held out).
    Table,
    /// Dishwasher (held out).
    Dishwasher,
    /// Oven (held out).
    Oven,
    /// Washing machine (held out).
    WashingMachine,
    /// Door (held out).
    Door,
}

impl Category {
    /// Every category, training categories first, in the paper's order.
    pub const ALL: [Category; 21] = [
        Category::Stapler,
        Category::TrashCan,
        Category::StorageFurniture,
        Category::Window,
        Category::Toilet,
        Category::Laptop,
        Category::Kettle,
        Category::Switch,
        Category::Refrigerator,
        Category::FoldingChair,
        Category::Microwave,
        Category::Bucket,
        Category::Safe,
        Category::Phone,
        Category::KitchenPot,
        Category::Box,
        Category::Table,
        Category::Dishwasher,
        Category::Oven,
        Category::WashingMachine,
        Category::Door,
    ];

    /// The id prefix (`trash_can`, …).
    pub fn name(self) -> &'static str {
        match self {
            Category::Stapler => "stapler",
            Category::TrashCan => "trash_can",
            Category::StorageFurniture => "storage_furniture",
            Category::Window => "window",
            Category::Toilet => "toilet",
            Category::Laptop => "laptop",
            Category::Kettle => "kettle",
            Category::Switch => "switch",
            Category::Refrigerator => "refrigerator",
            Category::FoldingChair => "folding_chair",
            Category::Microwave => "microwave",
            Category::Bucket => "bucket",
            Category::Safe => "safe",
            Category::Phone => "phone",
            Category::KitchenPot => "kitchen_pot",
            Category::Box => "box",
            Category::Table => "table",
            Category::Dishwasher => "dishwasher",
            Category::Oven => "oven",
            Category::WashingMachine => "washing_machine",
            Category::Door => "door",
        }
    }

    /// The category with this id prefix.
    pub fn from_name(s: &str) -> Option<Category> {
        Category::ALL.iter().copied().find(|c| c.name() == s)
    }

    /// One of the 11 training categories (else held out).
    pub fn is_training(self) -> bool {
        (self as usize) < 11
    }

    fn generator(self) -> Generator {
        match self {
            Category::Stapler => families::stapler::generate,
            Category::TrashCan => families::trash_can::generate,
            Category::StorageFurniture => families::storage_furniture::generate,
            Category::Window => families::window::generate,
            Category::Toilet => families::toilet::generate,
            Category::Laptop => families::laptop::generate,
            Category::Kettle => families::kettle::generate,
            Category::Switch => families::switch::generate,
            Category::Refrigerator => families::refrigerator::generate,
            Category::FoldingChair => families::folding_chair::generate,
            Category::Microwave => families::microwave::generate,
            Category::Bucket => families::bucket::generate,
            Category::Safe => families::safe::generate,
            Category::Phone => families::phone::generate,
            Category::KitchenPot => families::kitchen_pot::generate,
            Category::Box => families::box_::generate,
            Category::Table => families::table::generate,
            Category::Dishwasher => families::dishwasher::generate,
            Category::Oven => families::oven::generate,
            Category::WashingMachine => families::washing_machine::generate,
            Category::Door => families::door::generate,
        }
    }

    /// Number of instances.
    pub fn count(self) -> usize {
        if self.is_training() {
            TRAIN_PER_CATEGORY + TEST_PER_TRAIN_CATEGORY
        } else {
            PER_HELD_OUT_CATEGORY
        }
    }
}

/// Which part of the benchmark an instance belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Training instance of a training category.
    Train,
    /// Novel instance of a training category (the paper's "train categories, test instances").
    TestInstance,
    /// Instance of a held-out category.
    TestCategory,
}

impl Split {
    /// Text form.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::TestInstance => "test_instance",
            Split::TestCategory => "test_category",
        }
    }

    /// Parse the text form.
    pub fn from_name(s: &str) -> Option<Split> {
        [Split::Train, Split::TestInstance, Split::TestCategory]
            .into_iter()
            .find(|x| x.name() == s)
    }
}

/// One line of the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// Stable id, `{category}-{index:04}`.
    pub id: String,
    /// Category.
    pub category: Category,
    /// Split.
    pub split: Split,
    /// Seed of the generator.
    pub seed: u64,
    /// Target part (short name).
    pub part: String,
    /// Its MJCF joint name.
    pub joint: String,
    /// Joint type.
    pub joint_type: JointType,
    /// Start ("closed") joint value [rad] or [m].
    pub closed: f64,
    /// Goal ("open") joint value [rad] or [m].
    pub open: f64,
    /// How the target moves.
    pub motion: Motion,
    /// Handle height above the floor at the start [m].
    pub handle_height_m: f64,
}

/// A generated instance.
#[derive(Debug, Clone)]
pub struct Instance {
    /// Its manifest line.
    pub entry: ManifestEntry,
    /// The object, placed.
    pub model: ObjectModel,
    /// Parameters the generator drew, in order (name, value; lengths [m], angles [rad]).
    pub params: Vec<(String, f64)>,
    /// Where the object stands.
    pub pose: Pose,
    /// Height of the stand under it [m] (0: on the floor).
    pub stand_m: f64,
    /// Target handle in the world at the start [m].
    pub handle_world_m: [f64; 3],
}

/// An id that is not in the benchmark.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BenchmarkError {
    /// Malformed or unknown id.
    #[error(
        "unknown benchmark instance '{id}': ids are <category>-<index>, e.g. microwave-0007; categories: {categories}"
    )]
    UnknownId {
        /// The id given.
        id: String,
        /// Known categories.
        categories: String,
    },
    /// Unknown training variant.
    #[error("unknown training variant in '{id}': variants are {variants}")]
    UnknownVariant {
        /// The id given.
        id: String,
        /// Known variant prefixes.
        variants: String,
    },
    /// Index beyond the category's instances.
    #[error("benchmark instance '{id}': category '{category}' has instances 0 … {last}")]
    IndexOutOfRange {
        /// The id given.
        id: String,
        /// Category name.
        category: String,
        /// Last valid index.
        last: usize,
    },
    /// A placement value outside its domain ([`Placement::validate`]).
    #[error("benchmark instance '{id}': {error}")]
    Placement {
        /// The id given.
        id: String,
        /// Which value and why.
        error: crate::model::PoseError,
    },
}

/// Seed of instance `index` of `category` (FNV-1a of the category name, mixed with the index).
pub fn seed_of(category: Category, index: usize) -> u64 {
    seed_of_prefix(category.name(), index)
}

/// Seed of instance `index` of an id prefix (FNV-1a of the prefix, mixed with the index).
fn seed_of_prefix(prefix: &str, index: usize) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in prefix.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// Split of instance `index` of `category`.
pub fn split_of(category: Category, index: usize) -> Split {
    if !category.is_training() {
        Split::TestCategory
    } else if index < TRAIN_PER_CATEGORY {
        Split::Train
    } else {
        Split::TestInstance
    }
}

/// The world point where the target's handle starts, and the yaw of the object, for a motion
/// kind. The door and drawer points are those of the default cabinet, whose placement was found by
/// a grid search over episode success; the others put the handle where the part's whole path stays
/// within the arm's reach from the robot's side.
pub fn placement(motion: Motion) -> ([f64; 3], f64) {
    match motion {
        Motion::VerticalDoor => ([0.92, -0.26, 1.00], -0.6),
        Motion::Drawer => ([0.79, -0.45, 1.15], -0.6),
        Motion::Slide => ([0.80, -0.42, 1.05], -0.6),
        Motion::DropDown => ([0.86, -0.40, 1.20], -0.3),
        Motion::Lid => ([0.67, -0.37, 0.85], 1.12),
        Motion::Lever => ([0.80, -0.40, 0.95], -0.6),
        Motion::Lift => ([0.72, -0.40, 0.75], -0.6),
        Motion::Bail => ([0.72, -0.40, 0.85], -0.6),
    }
}

/// [`placement`] with the per-category exceptions found by
/// `cargo run --release -p flowbot-tools --example category_placement` (objects/README.md lists
/// each with its measured success): the refrigerator's tall door and the room door's wide leaf
/// need the object turned further so that their sweep clears the robot's pedestal and arm; the
/// toilet faces the robot so the arm does not cross the cistern; the dishwasher stands higher
/// and the switch turns further so that the wrist stays within its limits.
pub fn category_placement(category: Category, motion: Motion) -> ([f64; 3], f64) {
    match category {
        Category::Refrigerator => ([0.92, -0.26, 1.00], -0.9),
        Category::Door => ([0.92, -0.26, 1.00], -1.2),
        Category::Toilet => ([0.55, -0.31, 0.55], -0.5),
        Category::Dishwasher => ([0.86, -0.40, 1.30], -0.3),
        Category::Switch => ([0.76, -0.47, 0.85], -0.9),
        _ => placement(motion),
    }
}

/// Parse an id into its category and index.
pub fn parse_id(id: &str) -> Result<(Category, usize), BenchmarkError> {
    let unknown = || BenchmarkError::UnknownId {
        id: id.into(),
        categories: Category::ALL
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", "),
    };
    let (cat, idx) = id.rsplit_once('-').ok_or_else(unknown)?;
    let category = Category::from_name(cat).ok_or_else(unknown)?;
    let index: usize = idx.parse().map_err(|_| unknown())?;
    if index >= category.count() {
        return Err(BenchmarkError::IndexOutOfRange {
            id: id.into(),
            category: cat.into(),
            last: category.count() - 1,
        });
    }
    Ok((category, index))
}

/// Parse a benchmark id or a training variant's id (`storage_furniture+flap-0003`) into its
/// category, variant and index.
pub fn parse_any_id(
    id: &str,
) -> Result<(Category, Option<&'static Variant>, usize), BenchmarkError> {
    let Some((head, idx)) = id.rsplit_once('-') else {
        return parse_id(id).map(|(c, i)| (c, None, i));
    };
    let Some((cat, var)) = head.split_once('+') else {
        return parse_id(id).map(|(c, i)| (c, None, i));
    };
    let known = || {
        VARIANTS
            .iter()
            .map(|v| v.prefix())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let variant = VARIANTS
        .iter()
        .find(|v| v.category.name() == cat && v.name == var)
        .ok_or_else(|| BenchmarkError::UnknownVariant {
            id: id.into(),
            variants: known(),
        })?;
    let index: usize = idx.parse().map_err(|_| BenchmarkError::UnknownVariant {
        id: id.into(),
        variants: known(),
    })?;
    if index >= MAX_VARIANT_INSTANCES {
        return Err(BenchmarkError::IndexOutOfRange {
            id: id.into(),
            category: head.into(),
            last: MAX_VARIANT_INSTANCES - 1,
        });
    }
    Ok((variant.category, Some(variant), index))
}

/// The ids of the first `per_variant` instances of every training variant, variant by variant.
pub fn variant_ids(per_variant: usize) -> Vec<String> {
    VARIANTS
        .iter()
        .flat_map(|v| {
            (0..per_variant.min(MAX_VARIANT_INSTANCES))
                .map(move |i| format!("{}-{i:04}", v.prefix()))
        })
        .collect()
}

/// The manifest lines of the first `per_variant` instances of every training variant, in
/// [`variant_ids`] order.
pub fn variant_manifest(per_variant: usize) -> Vec<ManifestEntry> {
    variant_manifest_of(per_variant, &[])
}

/// As [`variant_manifest`], for the variants whose id prefixes are in `prefixes` only (empty:
/// all), in the order of [`VARIANTS`].
pub fn variant_manifest_of(per_variant: usize, prefixes: &[String]) -> Vec<ManifestEntry> {
    VARIANTS
        .iter()
        .filter(|v| prefixes.is_empty() || prefixes.contains(&v.prefix()))
        .flat_map(|v| {
            (0..per_variant.min(MAX_VARIANT_INSTANCES))
                .map(move |i| generate_variant(v, i, None).entry)
        })
        .collect()
}

/// The training variant whose id prefix is `prefix` (`kettle+bail`).
pub fn variant_by_prefix(prefix: &str) -> Option<&'static Variant> {
    VARIANTS.iter().find(|v| v.prefix() == prefix)
}

/// Generate instance `id` (a benchmark id or a training variant's).
pub fn instance(id: &str) -> Result<Instance, BenchmarkError> {
    instance_placed(id, None)
}

/// Where to put an instance instead of its category's [`placement`]: the world point for the
/// target handle at the start [m] and the object's yaw [rad] (the seeded jitter still applies).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Handle position at the start [m]: x and y within ±4 m of the robot's base, z within
    /// 0 … 3 m (on or above the floor); see [`crate::model::check_placement`].
    pub handle_m: [f64; 3],
    /// Yaw of the object [rad], within ±2π.
    pub yaw_rad: f64,
}

impl Placement {
    /// Check the bounds documented on the fields; errors name `placement.handle_m[i]` or
    /// `placement.yaw_rad`.
    pub fn validate(&self) -> Result<(), crate::model::PoseError> {
        crate::model::check_placement(
            self.handle_m,
            self.yaw_rad,
            [
                "placement.handle_m[0]",
                "placement.handle_m[1]",
                "placement.handle_m[2]",
                "placement.yaw_rad",
            ],
        )
    }
}

/// Generate instance `id`, placed at `placement` when given.
pub fn instance_placed(id: &str, placement: Option<Placement>) -> Result<Instance, BenchmarkError> {
    let (category, variant, index) = parse_any_id(id)?;
    if let Some(p) = &placement {
        p.validate().map_err(|error| BenchmarkError::Placement {
            id: id.into(),
            error,
        })?;
    }
    Ok(match variant {
        None => generate(category, index, placement),
        Some(v) => generate_variant(v, index, placement),
    })
}

/// The object of instance `id` (the same as `instance(id)?.model`).
pub fn build(id: &str) -> Result<ObjectModel, BenchmarkError> {
    Ok(instance(id)?.model)
}

fn generate(category: Category, index: usize, placed: Option<Placement>) -> Instance {
    let id = format!("{}-{index:04}", category.name());
    let seed = seed_of(category, index);
    let split = split_of(category, index);
    generate_with(category, category.generator(), id, seed, split, placed)
}

fn generate_variant(v: &Variant, index: usize, placed: Option<Placement>) -> Instance {
    let prefix = v.prefix();
    let id = format!("{prefix}-{index:04}");
    let seed = seed_of_prefix(&prefix, index);
    generate_with(v.category, v.generator, id, seed, Split::Train, placed)
}

fn generate_with(
    category: Category,
    generator: Generator,
    id: String,
    seed: u64,
    split: Split,
    placed: Option<Placement>,
) -> Instance {
    let mut rng = Rng::new(seed);
    let mut g: Generated = generator(&mut rng);
    // Parts that gravity would move stay where they are left (friction stay hinges, balanced
    // doors): otherwise a lid let go short of vertical falls shut.
    hold_parts(&mut g.root, &g.look);
    // "Open" is the joint's stop, as in the paper (fully open = the end of the joint range): the
    // range is cut to [closed, open], so a part cannot be opened past its goal.
    for p in &g.parts {
        set_range(
            &mut g.root,
            &p.joint,
            p.closed.min(p.open),
            p.closed.max(p.open),
        );
    }
    let (target, yaw0) = match placed {
        Some(p) => (p.handle_m, p.yaw_rad),
        None => category_placement(category, g.motion),
    };
    // Jitter: ±3 cm in x and y, ±2 cm in height, ±0.06 rad of yaw.
    let jx = rng.p("place_dx_m", -0.03, 0.03);
    let jy = rng.p("place_dy_m", -0.03, 0.03);
    let jz = rng.p("place_dz_m", -0.02, 0.02);
    let yaw = yaw0 + rng.p("place_dyaw_rad", -0.06, 0.06);
    let h = g.handle;
    // Raise the object on a stand until its handle is at the target height (never lower it).
    let stand = (target[2] + jz - h[2]).max(0.0);
    let (s, c) = yaw.sin_cos();
    let hx = c * h[0] - s * h[1];
    let hy = s * h[0] + c * h[1];
    let pose = Pose {
        position_m: [target[0] + jx - hx, target[1] + jy - hy, 0.0],
        yaw_rad: yaw,
    };
    let handle_world = [target[0] + jx, target[1] + jy, h[2] + stand];
    let model = finish(&id, g.root, &g.parts, pose, stand, g.free_base, g.look);
    let part = model
        .part(&g.target)
        .expect("generator names its target")
        .clone();
    Instance {
        entry: ManifestEntry {
            id: id.clone(),
            category,
            split,
            seed,
            part: part.name.clone(),
            joint: part.joint.clone(),
            joint_type: part.joint_type,
            closed: part.closed,
            open: part.open,
            motion: g.motion,
            handle_height_m: handle_world[2],
        },
        model,
        params: rng.params,
        pose,
        stand_m: stand,
        handle_world_m: handle_world,
    }
}

/// Share of a movable part's weight carried by its counterbalance
/// ([`crate::builder::Body::hold_against_gravity`]).
pub const COUNTERBALANCE: f64 = 0.9;
/// Friction of a movable part's joint as a multiple of the gravity load its counterbalance leaves.
pub const HOLD_FACTOR: f64 = 2.0;

fn set_range(b: &mut crate::builder::Body, joint: &str, lo: f64, hi: f64) {
    if let Some(j) = &mut b.joint
        && j.name == joint
    {
        j.range = (lo, hi);
    }
    for c in &mut b.children {
        set_range(c, joint, lo, hi);
    }
}

fn hold_parts(b: &mut crate::builder::Body, look: &crate::builder::Look) {
    if b.joint.is_some() {
        b.hold_against_gravity(look, COUNTERBALANCE, HOLD_FACTOR);
    }
    for c in &mut b.children {
        hold_parts(c, look);
    }
}

/// Every instance id, category by category.
pub fn ids() -> Vec<String> {
    ids_in(None, None)
}

/// The manifest: one entry per instance, in id order.
pub fn manifest() -> Vec<ManifestEntry> {
    Category::ALL
        .iter()
        .flat_map(|c| (0..c.count()).map(move |i| generate(*c, i, None).entry))
        .collect()
}

/// Ids of one split (and optionally one category).
pub fn ids_in(split: Option<Split>, category: Option<Category>) -> Vec<String> {
    Category::ALL
        .iter()
        .filter(|c| category.is_none_or(|k| k == **c))
        .flat_map(|c| {
            (0..c.count())
                .filter(move |i| split.is_none_or(|s| split_of(*c, *i) == s))
                .map(move |i| format!("{}-{i:04}", c.name()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn when_ids_are_parsed_expect_round_trip_and_named_errors() {
        for id in ids() {
            let (c, i) = parse_id(&id).unwrap();
            assert_eq!(format!("{}-{i:04}", c.name()), id);
        }
        assert!(matches!(
            parse_id("spaceship-0001"),
            Err(BenchmarkError::UnknownId { .. })
        ));
        assert!(matches!(
            parse_id("microwave-9999"),
            Err(BenchmarkError::IndexOutOfRange { .. })
        ));
        assert!(matches!(
            parse_id("microwave"),
            Err(BenchmarkError::UnknownId { .. })
        ));
    }

    #[test]
    fn when_a_variant_id_is_parsed_expect_its_variant_or_a_named_error() {
        for id in variant_ids(3) {
            let inst = instance(&id).unwrap();
            assert_eq!(inst.entry.id, id);
            assert_eq!(inst.entry.split, Split::Train, "{id}");
            assert!(inst.entry.category.is_training(), "{id}");
        }
        assert_eq!(variant_ids(2).len(), 2 * VARIANTS.len());
        assert_eq!(variant_ids(0).len(), 0);
        let e = instance("storage_furniture+hatch-0001").unwrap_err();
        assert!(matches!(e, BenchmarkError::UnknownVariant { .. }), "{e}");
        assert!(e.to_string().contains("storage_furniture+flap"), "{e}");
        assert!(matches!(
            instance("kettle+lift-0100").unwrap_err(),
            BenchmarkError::IndexOutOfRange { .. }
        ));
        assert!(matches!(
            instance("kettle+lift-x").unwrap_err(),
            BenchmarkError::UnknownVariant { .. }
        ));
        // The benchmark's own ids do not take a variant.
        assert!(parse_id("kettle+lift-0001").is_err());
    }

    #[test]
    fn when_a_variant_is_generated_expect_its_own_motion_and_seed() {
        let flap = instance("storage_furniture+flap-0000").unwrap();
        assert_eq!(flap.entry.motion, Motion::DropDown);
        assert_eq!(flap.entry.part, "flap");
        assert_eq!(flap.entry.joint_type, JointType::Revolute);
        let lift = instance("kettle+lift-0000").unwrap();
        assert_eq!(lift.entry.motion, Motion::Lift);
        assert_eq!(lift.entry.joint_type, JointType::Prismatic);
        assert_ne!(flap.entry.seed, seed_of(Category::StorageFurniture, 0));
        assert_ne!(lift.entry.seed, seed_of(Category::Kettle, 0));
        let again = instance("kettle+lift-0000").unwrap();
        assert_eq!(again.model, lift.model);
        let bail = instance("kettle+bail-0000").unwrap();
        assert_eq!(bail.entry.motion, Motion::Bail);
        assert_eq!(bail.entry.part, "bail");
        assert_eq!(bail.entry.joint_type, JointType::Revolute);
        let bin = instance("trash_can+lift-0000").unwrap();
        assert_eq!(bin.entry.motion, Motion::Lift);
        assert_eq!(bin.entry.joint_type, JointType::Prismatic);
        let compact = instance("laptop+compact-0000").unwrap();
        assert_eq!(compact.entry.motion, Motion::Lid);
        assert_eq!(compact.entry.joint_type, JointType::Revolute);
        assert_ne!(compact.entry.seed, seed_of(Category::Laptop, 0));
        // The compact clamshell is narrower than every laptop of the benchmark (0.30–0.36 m).
        let width = |i: &Instance| i.params.iter().find(|p| p.0 == "width_m").unwrap().1;
        for k in 0..5 {
            let c = instance(&format!("laptop+compact-{k:04}")).unwrap();
            assert!(width(&c) <= 0.16, "{}", width(&c));
        }
        assert!(width(&instance("laptop-0000").unwrap()) >= 0.30);
        // The benchmark's instances do not use the variants.
        assert!(
            manifest()
                .iter()
                .all(|e| e.motion != Motion::Lift || e.category == Category::KitchenPot)
        );
        assert!(
            manifest()
                .iter()
                .all(|e| e.motion != Motion::Bail || e.category == Category::Bucket)
        );
    }

    #[test]
    fn when_instances_are_generated_twice_expect_identical_models() {
        for c in Category::ALL {
            let id = format!("{}-0003", c.name());
            let a = instance(&id).unwrap();
            let b = instance(&id).unwrap();
            assert_eq!(a.model, b.model, "{id}");
            assert_eq!(a.params, b.params, "{id}");
        }
    }

    #[test]
    fn when_an_instance_is_built_expect_its_goal_at_the_joint_stop() {
        for c in Category::ALL {
            for i in [0, c.count() - 1] {
                let inst = generate(c, i, None);
                let e = &inst.entry;
                let needle = format!("name=\"{}\"", e.joint);
                let line = inst
                    .model
                    .worldbody_xml
                    .lines()
                    .find(|l| l.contains(&needle))
                    .unwrap_or_else(|| panic!("{}: joint {} not in the MJCF", e.id, e.joint));
                let range = line
                    .split("range=\"")
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap();
                let r: Vec<f64> = range.split(' ').map(|v| v.parse().unwrap()).collect();
                assert_eq!(
                    r,
                    vec![e.closed.min(e.open), e.closed.max(e.open)],
                    "{}",
                    e.id
                );
                assert!(
                    (e.open - e.closed).abs() > 0.05,
                    "{}: goal too close to the start",
                    e.id
                );
            }
        }
    }

    #[test]
    fn when_the_split_is_counted_expect_the_paper_shape() {
        let m = manifest();
        let train_cats: std::collections::BTreeSet<_> = m
            .iter()
            .filter(|e| e.split == Split::Train)
            .map(|e| e.category)
            .collect();
        assert_eq!(train_cats.len(), 11);
        assert!(
            m.iter()
                .all(|e| e.category.is_training() != (e.split == Split::TestCategory))
        );
        assert_eq!(
            m.iter().filter(|e| e.split == Split::TestCategory).count(),
            10 * PER_HELD_OUT_CATEGORY
        );
        assert_eq!(
            m.iter().filter(|e| e.split == Split::Train).count(),
            11 * TRAIN_PER_CATEGORY
        );
    }
}
