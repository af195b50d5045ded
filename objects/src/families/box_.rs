//! Storage box with a hinged lid (250–400 × 200–300 mm, 120–200 mm high).

use super::parts::{Dyn, Handle, closed_box, lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Look};

/// Generate one box.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.25, 0.40);
    let d = r.p("depth_m", 0.20, 0.30);
    let h = r.p("height_m", 0.12, 0.20);
    let t = 0.01;
    let mut root = Body::new("base", [0.0; 3]);
    closed_box(&mut root, d, w, h - t, t);
    let l = lid(
        "lid",
        [d / 2.0, 0.0, h - t + 0.001],
        d,
        w,
        0.012,
        0.04,
        Handle::draw(r, 0.08, 0.14),
        r.p("lid_range_rad", 1.8, 2.0),
        r.p("goal_rad", 1.3, 1.5),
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
            density_kg_m3: 700.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::WOOD,
            front_rgba: colours::WOOD,
        },
        free_base: false,
    }
}
