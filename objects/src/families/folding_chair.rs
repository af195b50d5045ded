//! Folding chair: legs and a backrest with the seat folded up against it; the seat unfolds on a
//! hinge at seat height (about 450 mm) down to horizontal. Seats are typically 380–440 mm square.

use super::parts::{Dyn, Handle, dropdown_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one folding chair.
pub fn generate(r: &mut Rng) -> Generated {
    let s = r.p("seat_size_m", 0.36, 0.42);
    let seat_z = r.p("seat_height_m", 0.43, 0.47);
    let back_h = r.p("backrest_top_m", 0.78, 0.85);
    let tube = 0.012;
    let mut root = Body::new("base", [0.0; 3]);
    let hw = s / 2.0 + 0.02;
    // Rear legs and backrest frame at x = +0.05; front legs slanting forward at the floor.
    for (i, y) in [-hw, hw].iter().enumerate() {
        root.capsule(
            &format!("rear_leg{i}"),
            [0.05, *y, 0.0],
            [0.05, *y, back_h],
            tube,
            Class::Body,
        );
        root.capsule(
            &format!("front_leg{i}"),
            [-0.30, *y, 0.0],
            [0.05, *y, seat_z],
            tube,
            Class::Body,
        );
    }
    root.span(
        "backrest",
        [0.04, -hw, back_h - 0.18],
        [0.06, hw, back_h],
        Class::Body,
    );
    root.capsule(
        "cross_bar",
        [0.05, -hw, 0.15],
        [0.05, hw, 0.15],
        tube,
        Class::Body,
    );
    let seat = dropdown_door(
        "seat",
        [0.02, 0.0, seat_z],
        s,
        s,
        0.02,
        0.04,
        Handle::draw(r, 0.14, 0.22),
        1.6,
        r.p("goal_rad", 1.35, 1.5),
        Dyn::hinge(r),
    );
    let handle = seat.handle;
    root.child(seat.body);
    Generated {
        root,
        parts: vec![seat.decl],
        target: "seat".into(),
        handle,
        motion: Motion::DropDown,
        look: Look {
            density_kg_m3: 700.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::STEEL,
            front_rgba: colours::WOOD,
        },
        free_base: false,
    }
}
