//! Oven: a 600 mm cube-like box (built-in ovens are 595 × 550 × 595 mm) whose door drops down on
//! a hinge at its bottom edge, bar handle along the top.

use super::parts::{Dyn, Handle, carcass, dropdown_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one oven.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.55, 0.60);
    let d = r.p("depth_m", 0.50, 0.56);
    let h = r.p("height_m", 0.55, 0.60);
    let panel = r.p("control_panel_m", 0.08, 0.11);
    let t = 0.02;
    let mut root = Body::new("base", [0.0; 3]);
    carcass(&mut root, "", d, w, h, t, 0.0);
    root.span(
        "control_panel",
        [-d / 2.0 - 0.001 - 0.03, -w / 2.0, h - panel],
        [-d / 2.0, w / 2.0, h],
        Class::Body,
    );
    let door_h = h - panel - 0.008;
    let door = dropdown_door(
        "door",
        [-d / 2.0 - 0.001, 0.0, 0.004],
        w - 0.004,
        door_h,
        0.035,
        0.04,
        Handle::draw(r, 0.30, 0.42),
        r.p("door_range_rad", 1.55, 1.65),
        r.p("goal_rad", 1.2, 1.4),
        Dyn::hinge(r),
    );
    let handle = door.handle;
    root.child(door.body);
    Generated {
        root,
        parts: vec![door.decl],
        target: "door".into(),
        handle,
        motion: Motion::DropDown,
        look: Look {
            density_kg_m3: 500.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::STEEL,
            front_rgba: colours::GLASS,
        },
        free_base: false,
    }
}
