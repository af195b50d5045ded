//! Microwave oven: a box with a control panel on the right and a door hinged on the left.
//! Typical countertop units are 440–520 mm wide, 330–400 mm deep and 260–310 mm high.

use super::parts::{Dyn, Handle, carcass, vertical_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one microwave.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.44, 0.52);
    let d = r.p("depth_m", 0.33, 0.40);
    let h = r.p("height_m", 0.26, 0.31);
    let panel = r.p("control_panel_m", 0.10, 0.13);
    let t = 0.012;
    let mut root = Body::new("base", [0.0; 3]);
    carcass(&mut root, "", d, w, h, t, 0.0);
    root.span(
        "control_panel",
        [-d / 2.0 - 0.001 - t, w / 2.0 - panel, 0.0],
        [-d / 2.0, w / 2.0, h],
        Class::Body,
    );
    let door_w = w - panel - 0.004;
    let door_h = h - 0.006;
    let range = r.p("door_range_rad", 1.75, 2.0);
    let handle = Handle::draw(r, 0.12, 0.18);
    let door = vertical_door(
        "door",
        [-d / 2.0 - 0.001, -w / 2.0, 0.003],
        door_w,
        door_h,
        0.02,
        door_h / 2.0,
        handle,
        range,
        1.57,
        Dyn::hinge(r),
    );
    let handle_pos = door.handle;
    root.child(door.body);
    Generated {
        root,
        parts: vec![door.decl],
        target: "door".into(),
        handle: handle_pos,
        motion: Motion::VerticalDoor,
        look: Look {
            density_kg_m3: 500.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::ENAMEL,
            front_rgba: colours::GLASS,
        },
        free_base: false,
    }
}
