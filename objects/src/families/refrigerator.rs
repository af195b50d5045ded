//! Refrigerator: a tall carcass with a freezer drawer at the bottom and the fridge door above,
//! hinged on the left. Typical free-standing units are 550–700 mm wide, 600–700 mm deep,
//! 1.5–1.85 m high.

use super::parts::{Dyn, Handle, carcass, drawer, vertical_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Look};

/// Generate one refrigerator.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.55, 0.62);
    let d = r.p("depth_m", 0.60, 0.68);
    let h = r.p("height_m", 1.50, 1.80);
    let freezer_h = r.p("freezer_height_m", 0.30, 0.40);
    let t = 0.03;
    let mut root = Body::new("base", [0.0; 3]);
    carcass(&mut root, "", d, w, h, t, 0.0);
    let front = -d / 2.0 - 0.001;
    let fz = drawer(
        "freezer",
        [front, 0.0, t + 0.005],
        [d - t - 0.05, w - 2.0 * t - 0.01, freezer_h - 0.04],
        (w - 0.004, freezer_h - 0.01),
        0.04,
        Handle::draw(r, 0.25, 0.35),
        0.35,
        0.3,
        Dyn::slide(r),
    );
    root.child(fz.body);
    let z0 = freezer_h + 0.004;
    let door_h = h - z0 - 0.003;
    // Handle about 1.05 m above the floor (a vertical bar at the free edge).
    let handle_z = (r.p("handle_height_m", 1.0, 1.1) - z0).clamp(0.15, door_h - 0.15);
    let door = vertical_door(
        "door",
        [front, -w / 2.0, z0],
        w - 0.004,
        door_h,
        0.05,
        handle_z,
        Handle::draw(r, 0.25, 0.35),
        r.p("door_range_rad", 1.8, 2.0),
        1.57,
        Dyn::hinge(r),
    );
    let handle = door.handle;
    root.child(door.body);
    Generated {
        root,
        parts: vec![door.decl, fz.decl],
        target: "door".into(),
        handle,
        motion: Motion::VerticalDoor,
        look: Look {
            density_kg_m3: 300.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::ENAMEL,
            front_rgba: colours::ENAMEL,
        },
        free_base: false,
    }
}
