//! Bucket (250–300 mm diameter, 250–300 mm high) with a bail handle pivoting on its rim: the bail
//! starts lying on the far side and is raised upright. A grip on the bail's bar gives the jaw a
//! hold.

use super::parts::{Dyn, Handle, bail, bail_ears};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one bucket.
pub fn generate(r: &mut Rng) -> Generated {
    let rad = r.p("radius_m", 0.12, 0.15);
    let h = r.p("height_m", 0.25, 0.30);
    let bail_h = r.p("bail_height_m", 0.15, 0.20);
    let lying = r.p("bail_rest_angle_rad", 1.15, 1.35);
    let mut root = Body::new("base", [0.0; 3]);
    root.cylinder("body", [0.0, 0.0, 0.0], [0.0, 0.0, h], rad, Class::Body);
    bail_ears(&mut root, rad, 0.015, 0.01, (h - 0.04, h - 0.005));
    // The bail: upright at q = 0, arms at y = ±(rad + 0.015); closed = lying toward +x.
    let d = Dyn {
        damping: r.u(0.05, 0.2),
        frictionloss: r.u(0.02, 0.1),
    };
    let hnd = Handle::draw(r, 0.07, 0.10);
    let b = bail(
        "bail",
        [0.0, 0.0, h - 0.02],
        rad + 0.015,
        bail_h,
        lying,
        hnd,
        d,
    );
    let handle = b.handle;
    root.child(b.body);
    Generated {
        root,
        parts: vec![b.decl],
        target: "bail".into(),
        handle,
        motion: Motion::Bail,
        look: Look {
            density_kg_m3: 900.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::PLASTIC,
            front_rgba: colours::STEEL,
        },
        free_base: false,
    }
}
