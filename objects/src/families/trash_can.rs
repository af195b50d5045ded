//! Trash can with a lid hinged at the back (kitchen bins: 250–350 mm wide and deep, 450–650 mm
//! high).
//!
//! The lift-off variant ([`generate_lift`], training data only) is a storage bin whose lid
//! covers its whole top and lifts straight off by a bar at its centre.

use super::parts::{Dyn, Handle, closed_box, lid, lift_lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Look};

/// Generate one storage bin (250–350 mm wide and deep, 250–450 mm high) with a lift-off lid
/// (the target) overhanging its walls by 5 mm.
pub fn generate_lift(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.25, 0.35);
    let d = r.p("depth_m", 0.25, 0.35);
    let h = r.p("height_m", 0.25, 0.45);
    let t = 0.01;
    let mut root = Body::new("base", [0.0; 3]);
    closed_box(&mut root, d, w, h, t);
    let l = lift_lid(
        "lid",
        [0.0, 0.0, h + 0.001],
        (d + 0.01, w + 0.01),
        0.012,
        Handle::draw(r, 0.08, 0.14),
        0.4,
        r.p("goal_m", 0.14, 0.22),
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
            density_kg_m3: 900.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::PLASTIC,
            front_rgba: colours::STEEL,
        },
        free_base: false,
    }
}

/// Generate one trash can.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.26, 0.34);
    let d = r.p("depth_m", 0.26, 0.34);
    let h = r.p("height_m", 0.45, 0.60);
    let t = 0.01;
    let mut root = Body::new("base", [0.0; 3]);
    closed_box(&mut root, d, w, h - t, t);
    let l = lid(
        "lid",
        [d / 2.0, 0.0, h - t + 0.001],
        d + 0.01,
        w + 0.01,
        0.015,
        0.05,
        Handle::draw(r, 0.10, 0.16),
        r.p("lid_range_rad", 1.7, 1.9),
        r.p("goal_rad", 1.3, 1.45),
        Dyn::hinge(r),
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
            density_kg_m3: 900.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::STEEL,
            front_rgba: colours::PLASTIC,
        },
        free_base: false,
    }
}
