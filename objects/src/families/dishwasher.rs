//! Dishwasher: 600 mm wide, 550–600 mm deep, 820–870 mm high (the standard built-in size), door
//! dropping down on a hinge above the toe kick, bar handle along the top.

use super::parts::{Dyn, Handle, carcass, dropdown_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one dishwasher.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.58, 0.60);
    let d = r.p("depth_m", 0.55, 0.60);
    let h = r.p("height_m", 0.82, 0.87);
    let kick = r.p("toe_kick_m", 0.08, 0.12);
    let t = 0.02;
    let mut root = Body::new("base", [0.0; 3]);
    carcass(&mut root, "", d, w, h, t, 0.0);
    root.span(
        "toe_kick",
        [-d / 2.0 - 0.001 - 0.02, -w / 2.0, 0.0],
        [-d / 2.0, w / 2.0, kick],
        Class::Body,
    );
    let door_h = h - kick - 0.006;
    let door = dropdown_door(
        "door",
        [-d / 2.0 - 0.001, 0.0, kick + 0.003],
        w - 0.004,
        door_h,
        0.04,
        0.05,
        Handle::draw(r, 0.30, 0.45),
        r.p("door_range_rad", 1.55, 1.65),
        r.p("goal_rad", 1.0, 1.2),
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
            density_kg_m3: 300.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::STEEL,
            front_rgba: colours::STEEL,
        },
        free_base: false,
    }
}
