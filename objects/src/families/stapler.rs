//! Stapler: a 150–200 mm base with the top arm hinged at its back end; the arm swings up. A grip
//! bar on top near the front end gives the jaw something to hold.

use super::parts::{Dyn, Handle, lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one stapler.
pub fn generate(r: &mut Rng) -> Generated {
    let len = r.p("length_m", 0.15, 0.20);
    let w = r.p("width_m", 0.04, 0.055);
    let base_h = r.p("base_height_m", 0.015, 0.022);
    let mut root = Body::new("base", [0.0; 3]);
    root.span(
        "base",
        [-len / 2.0, -w / 2.0, 0.0],
        [len / 2.0, w / 2.0, base_h],
        Class::Body,
    );
    root.span(
        "hinge_block",
        [len / 2.0 - 0.025, -w / 2.0, base_h],
        [len / 2.0, w / 2.0, base_h + 0.02],
        Class::Body,
    );
    let arm = lid(
        "arm",
        [len / 2.0 - 0.01, 0.0, base_h + 0.021],
        len - 0.01,
        w,
        0.018,
        0.03,
        Handle::draw(r, 0.045, 0.06),
        1.4,
        r.p("goal_rad", 1.0, 1.2),
        Dyn {
            damping: r.u(0.05, 0.15),
            frictionloss: r.u(0.02, 0.08),
        },
    );
    let handle = arm.handle;
    root.child(arm.body);
    Generated {
        root,
        parts: vec![arm.decl],
        target: "arm".into(),
        handle,
        motion: Motion::Lid,
        look: Look {
            density_kg_m3: 2000.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::PLASTIC,
            front_rgba: colours::STEEL,
        },
        free_base: false,
    }
}
