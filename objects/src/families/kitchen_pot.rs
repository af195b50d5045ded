//! Kitchen pot (a square casserole, 200–280 mm across and 120–180 mm high) whose lid lifts
//! straight up by its bar handle.

use super::parts::{Dyn, Handle, closed_box, lift_lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one pot.
pub fn generate(r: &mut Rng) -> Generated {
    let s = r.p("size_m", 0.20, 0.28);
    let h = r.p("height_m", 0.12, 0.18);
    let t = 0.006;
    let mut root = Body::new("base", [0.0; 3]);
    closed_box(&mut root, s, s, h, t);
    for (i, y) in [-1.0, 1.0].iter().enumerate() {
        root.capsule(
            &format!("side_handle{i}"),
            [0.0, y * s / 2.0, h - 0.03],
            [0.0, y * (s / 2.0 + 0.04), h - 0.03],
            0.01,
            Class::Body,
        );
    }
    let l = lift_lid(
        "lid",
        [0.0, 0.0, h + 0.001],
        (s + 0.01, s + 0.01),
        0.01,
        Handle::draw(r, 0.08, 0.12),
        0.4,
        r.p("goal_m", 0.15, 0.22),
        Dyn {
            damping: r.u(0.5, 1.5),
            frictionloss: r.u(0.1, 0.4),
        },
    );
    let handle = l.handle;
    root.child(l.body);
    Generated {
        root,
        parts: vec![l.decl],
        target: "lid".into(),
        handle,
        motion: Motion::Lift,
        look: Look {
            density_kg_m3: 1500.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::STEEL,
            front_rgba: colours::STEEL,
        },
        free_base: false,
    }
}
