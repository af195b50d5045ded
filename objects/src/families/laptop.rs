//! Laptop: a 300–360 × 210–250 mm base with the screen lid hinged at its back edge. The lid has a
//! grip bar on top near its front edge so the parallel jaw can hold it.

use super::parts::{Dyn, Handle, lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one laptop.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.30, 0.36);
    let d = r.p("depth_m", 0.21, 0.25);
    let base_h = r.p("base_thickness_m", 0.015, 0.022);
    let mut root = Body::new("base", [0.0; 3]);
    root.span(
        "base",
        [-d / 2.0, -w / 2.0, 0.0],
        [d / 2.0, w / 2.0, base_h],
        Class::Body,
    );
    let l = lid(
        "lid",
        [d / 2.0, 0.0, base_h + 0.001],
        d,
        w,
        0.008,
        0.04,
        Handle::draw(r, 0.08, 0.14),
        2.0,
        r.p("goal_rad", 1.4, 1.6),
        Dyn {
            damping: r.u(0.1, 0.3),
            frictionloss: r.u(0.1, 0.3),
        },
    );
    let handle = l.handle;
    root.child(l.body);
    Generated {
        root,
        parts: vec![l.decl],
        target: "lid".into(),
        handle,
        motion: Motion::Lid,
        look: Look {
            density_kg_m3: 1200.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::STEEL,
            front_rgba: colours::PLASTIC,
        },
        free_base: false,
    }
}
