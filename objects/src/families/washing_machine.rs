//! Front-loading washing machine: 600 × 600 × 850 mm (the standard under-counter size), with the
//! porthole door (square here) hinged on its left.

use super::parts::{Dyn, Handle, carcass, vertical_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one washing machine.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.58, 0.62);
    let d = r.p("depth_m", 0.50, 0.62);
    let h = r.p("height_m", 0.82, 0.86);
    let door_s = r.p("door_size_m", 0.32, 0.40);
    let t = 0.02;
    let mut root = Body::new("base", [0.0; 3]);
    carcass(&mut root, "", d, w, h, t, 0.0);
    // Front panel with the door opening left open behind the door.
    let front = -d / 2.0;
    let zc = r.p("door_centre_height_m", 0.40, 0.48);
    let (y0, y1) = (-door_s / 2.0, door_s / 2.0);
    let (z0, z1) = (zc - door_s / 2.0, zc + door_s / 2.0);
    root.span(
        "front_below",
        [front - t, -w / 2.0, 0.0],
        [front, w / 2.0, z0],
        Class::Body,
    );
    root.span(
        "front_above",
        [front - t, -w / 2.0, z1],
        [front, w / 2.0, h],
        Class::Body,
    );
    root.span(
        "front_left",
        [front - t, -w / 2.0, z0],
        [front, y0, z1],
        Class::Body,
    );
    root.span(
        "front_right",
        [front - t, y1, z0],
        [front, w / 2.0, z1],
        Class::Body,
    );
    let door = vertical_door(
        "door",
        [front - t - 0.001, y0 - 0.02, z0 - 0.02],
        door_s + 0.04,
        door_s + 0.04,
        0.03,
        (door_s + 0.04) / 2.0,
        Handle::draw(r, 0.10, 0.14),
        r.p("door_range_rad", 1.8, 2.1),
        1.57,
        Dyn::hinge(r),
    );
    let handle = door.handle;
    root.child(door.body);
    Generated {
        root,
        parts: vec![door.decl],
        target: "door".into(),
        handle,
        motion: Motion::VerticalDoor,
        look: Look {
            density_kg_m3: 400.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::ENAMEL,
            front_rgba: colours::GLASS,
        },
        free_base: false,
    }
}
