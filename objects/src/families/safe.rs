//! Safe: a thick-walled steel box with a heavy door hinged on the left. Typical small home safes
//! are 350–500 mm in each dimension with 30–50 mm walls.

use super::parts::{Dyn, Handle, carcass, vertical_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one safe.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.38, 0.50);
    let d = r.p("depth_m", 0.35, 0.45);
    let h = r.p("height_m", 0.38, 0.50);
    let t = r.p("wall_m", 0.03, 0.045);
    let mut root = Body::new("base", [0.0; 3]);
    carcass(&mut root, "", d, w, h, t, 0.0);
    let door_h = h - 0.006;
    let door = vertical_door(
        "door",
        [-d / 2.0 - 0.001, -w / 2.0, 0.003],
        w - 0.004,
        door_h,
        t,
        door_h / 2.0,
        Handle::draw(r, 0.10, 0.16),
        r.p("door_range_rad", 1.7, 2.0),
        1.57,
        Dyn {
            damping: r.u(1.0, 2.0),
            frictionloss: r.u(0.3, 0.8),
        },
    );
    let handle = door.handle;
    let mut door_body = door.body;
    // Dial beside the handle.
    door_body.cylinder(
        "dial",
        [-t, (w - 0.004) * 0.4, door_h * 0.7],
        [-t - 0.015, (w - 0.004) * 0.4, door_h * 0.7],
        0.025,
        Class::Handle,
    );
    root.child(door_body);
    Generated {
        root,
        parts: vec![door.decl],
        target: "door".into(),
        handle,
        motion: Motion::VerticalDoor,
        look: Look {
            density_kg_m3: 2000.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::PLASTIC,
            front_rgba: colours::STEEL,
        },
        free_base: false,
    }
}
