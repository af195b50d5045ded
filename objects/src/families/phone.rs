//! Flip phone: a 50–60 × 95–110 mm base with the display half hinged at its back end, a grip
//! ridge on top for the jaw.

use super::parts::{Dyn, Handle, lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one phone.
pub fn generate(r: &mut Rng) -> Generated {
    let len = r.p("length_m", 0.095, 0.11);
    let w = r.p("width_m", 0.05, 0.06);
    let base_h = r.p("base_thickness_m", 0.010, 0.014);
    let mut root = Body::new("base", [0.0; 3]);
    root.span(
        "base",
        [-len / 2.0, -w / 2.0, 0.0],
        [len / 2.0, w / 2.0, base_h],
        Class::Body,
    );
    let l = lid(
        "flip",
        [len / 2.0, 0.0, base_h + 0.001],
        len,
        w,
        0.009,
        0.03,
        Handle {
            length: w * 0.8,
            radius: r.u(0.006, 0.008),
            standoff: r.u(0.025, 0.03),
        },
        2.6,
        r.p("goal_rad", 1.3, 1.6),
        Dyn {
            damping: r.u(0.02, 0.06),
            frictionloss: r.u(0.01, 0.04),
        },
    );
    let handle = l.handle;
    root.child(l.body);
    Generated {
        root,
        parts: vec![l.decl],
        target: "flip".into(),
        handle,
        motion: Motion::Lid,
        look: Look {
            density_kg_m3: 1500.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::PLASTIC,
            front_rgba: colours::STEEL,
        },
        free_base: false,
    }
}
