//! Lever switch (a knife / breaker-style switch): a wall plate with a lever hanging from a
//! horizontal pivot, thrown by swinging it toward the operator and up. Levers of such switches are
//! 120–200 mm long.

use super::parts::{Dyn, Handle, lever};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one switch.
pub fn generate(r: &mut Rng) -> Generated {
    let plate_w = r.p("plate_width_m", 0.12, 0.16);
    let plate_h = r.p("plate_height_m", 0.22, 0.28);
    let len = r.p("lever_length_m", 0.14, 0.20);
    let mut root = Body::new("base", [0.0; 3]);
    // A wall section the plate is mounted on.
    root.span(
        "wall",
        [0.0, -0.2, 0.0],
        [0.08, 0.2, plate_h + 0.25],
        Class::Body,
    );
    let z_top = plate_h + 0.2;
    root.span(
        "plate",
        [-0.015, -plate_w / 2.0, 0.2],
        [0.0, plate_w / 2.0, z_top],
        Class::Body,
    );
    let pivot = [-0.035, 0.0, z_top - 0.03];
    root.span(
        "pivot_block",
        [-0.035, -0.03, z_top - 0.05],
        [-0.015, 0.03, z_top - 0.01],
        Class::Body,
    );
    let lev = lever(
        "lever",
        pivot,
        len,
        0.03,
        0.012,
        Handle::draw(r, 0.08, 0.10),
        1.6,
        r.p("goal_rad", 1.2, 1.45),
        Dyn {
            damping: r.u(0.1, 0.4),
            frictionloss: r.u(0.05, 0.2),
        },
    );
    let handle = lev.handle;
    root.child(lev.body);
    Generated {
        root,
        parts: vec![lev.decl],
        target: "lever".into(),
        handle,
        motion: Motion::Lever,
        look: Look {
            density_kg_m3: 900.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::ENAMEL,
            front_rgba: colours::PLASTIC,
        },
        free_base: false,
    }
}
