//! Procedural object families, one module per category. Every generator is seeded and returns the
//! object in its local frame (front toward −x, floor at z = 0, centred on the z axis) with its
//! movable parts, the target part, the target handle's position and the parameters it drew.

use rand::{Rng as _, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::builder::{Body, Look, PartDecl, V3};

pub mod parts;

pub mod box_;
pub mod bucket;
pub mod dishwasher;
pub mod door;
pub mod folding_chair;
pub mod kettle;
pub mod kitchen_pot;
pub mod laptop;
pub mod microwave;
pub mod oven;
pub mod phone;
pub mod refrigerator;
pub mod safe;
pub mod stapler;
pub mod storage_furniture;
pub mod switch;
pub mod table;
pub mod toilet;
pub mod trash_can;
pub mod washing_machine;
pub mod window;

/// How the target part moves, which decides where the object is placed relative to the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// Door on a vertical hinge, handle on its front face.
    VerticalDoor,
    /// Door on a horizontal hinge at its bottom edge, falling toward the robot.
    DropDown,
    /// Lid on a horizontal hinge at its back edge, handle on top.
    Lid,
    /// Lever hanging from a horizontal axis, swung toward the robot and up.
    Lever,
    /// Drawer pulled toward the robot.
    Drawer,
    /// Panel sliding sideways.
    Slide,
    /// Lid lifted straight up.
    Lift,
    /// Bucket bail raised from lying to upright.
    Bail,
}

/// Seeded draws that record every parameter they produce.
pub struct Rng {
    rng: ChaCha8Rng,
    /// Parameters drawn so far, in order.
    pub params: Vec<(String, f64)>,
}

impl Rng {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng {
            rng: ChaCha8Rng::seed_from_u64(seed),
            params: Vec::new(),
        }
    }

    /// Uniform in `lo..=hi` (not recorded).
    pub fn u(&mut self, lo: f64, hi: f64) -> f64 {
        if hi <= lo {
            return lo;
        }
        self.rng.random_range(lo..=hi)
    }

    /// Uniform in `lo..=hi`, recorded as parameter `name`.
    pub fn p(&mut self, name: &str, lo: f64, hi: f64) -> f64 {
        let v = self.u(lo, hi);
        self.params.push((name.into(), v));
        v
    }

    /// An integer in `lo..=hi`, recorded.
    pub fn int(&mut self, name: &str, lo: usize, hi: usize) -> usize {
        let v = self.rng.random_range(lo..=hi);
        self.params.push((name.into(), v as f64));
        v
    }

    /// True with probability `p`, recorded as 0 / 1.
    pub fn coin(&mut self, name: &str, p: f64) -> bool {
        let v = self.rng.random::<f64>() < p;
        self.params.push((name.into(), if v { 1.0 } else { 0.0 }));
        v
    }
}

/// What a family generator returns.
pub struct Generated {
    /// Root body (local frame; its name is replaced by the instance name).
    pub root: Body,
    /// Movable parts.
    pub parts: Vec<PartDecl>,
    /// Short name of the part to move.
    pub target: String,
    /// Centre of the target part's handle bar, closed state, local frame [m].
    pub handle: V3,
    /// How the target moves.
    pub motion: Motion,
    /// Materials.
    pub look: Look,
    /// Free-standing base (a free joint) instead of fixed.
    pub free_base: bool,
}

/// A family's generator.
pub type Generator = fn(&mut Rng) -> Generated;

/// Colours by material, for the families.
pub mod colours {
    /// White enamel (appliances).
    pub const ENAMEL: [f64; 4] = [0.9, 0.9, 0.88, 1.0];
    /// Brushed steel.
    pub const STEEL: [f64; 4] = [0.62, 0.63, 0.65, 1.0];
    /// Dark plastic.
    pub const PLASTIC: [f64; 4] = [0.2, 0.21, 0.23, 1.0];
    /// Light wood.
    pub const WOOD: [f64; 4] = [0.78, 0.66, 0.5, 1.0];
    /// Painted front.
    pub const FRONT: [f64; 4] = [0.86, 0.8, 0.7, 1.0];
    /// Glass-like grey.
    pub const GLASS: [f64; 4] = [0.55, 0.65, 0.7, 1.0];
}
