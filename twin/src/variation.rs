//! Seeded variation of the default scene for evaluation: cabinet size, placement and start state.
//!
//! Seed 0 is the embedded default scene unchanged; any other seed draws, uniformly:
//! width ±10 %, depth ±10 %, height ±5 %, plinth ±5 cm, position ±4 cm in x and y, yaw ±0.08 rad,
//! door range 80°–100°, drawer travel 0.25–0.32 m, initial opening 0–10 % of the range.

use flowbot_objects::CabinetParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::{ObjectConfig, SceneConfig};

/// The scene for `seed` (see the module documentation).
pub fn varied_scene(base: &SceneConfig, seed: u64) -> SceneConfig {
    let mut s = base.clone();
    if seed == 0 {
        return s;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    if let ObjectConfig::Cabinet(c) = &mut s.object {
        let d = CabinetParams::default();
        let mut f = |lo: f64, hi: f64| rng.random_range(lo..=hi);
        c.width_m = d.width_m * f(0.9, 1.1);
        c.depth_m = d.depth_m * f(0.9, 1.1);
        c.height_m = d.height_m * f(0.95, 1.05);
        c.plinth_m = d.plinth_m + f(-0.05, 0.05);
        c.pose.position_m[0] += f(-0.04, 0.04);
        c.pose.position_m[1] += f(-0.04, 0.04);
        c.pose.yaw_rad += f(-0.08, 0.08);
        c.door_range_rad = f(80.0, 100.0).to_radians();
        c.drawer_travel_m = f(0.25, 0.32);
    }
    s.task.initial_opening = rng.random_range(0.0..=0.1);
    s.observation.seed = seed;
    s
}
