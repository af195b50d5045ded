//! Toilet: bowl (about 360–400 mm wide, 500–560 mm deep, 400 mm high) with a cistern behind and a
//! seat lid hinged at the back of the bowl.

use super::parts::{Dyn, Handle, lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one toilet.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("bowl_width_m", 0.36, 0.40);
    let d = r.p("bowl_depth_m", 0.48, 0.55);
    let h = r.p("bowl_height_m", 0.38, 0.42);
    let tank_d = r.p("cistern_depth_m", 0.16, 0.20);
    let tank_h = r.p("cistern_height_m", 0.32, 0.38);
    let mut root = Body::new("base", [0.0; 3]);
    let back = d / 2.0;
    let front = -d / 2.0;
    root.span(
        "pedestal",
        [front + 0.08, -w / 2.0 + 0.06, 0.0],
        [back - tank_d, w / 2.0 - 0.06, h - 0.1],
        Class::Body,
    );
    root.span(
        "bowl",
        [front, -w / 2.0, h - 0.1],
        [back - tank_d, w / 2.0, h],
        Class::Body,
    );
    root.span(
        "cistern",
        [back - tank_d, -w / 2.0 - 0.02, 0.2],
        [back, w / 2.0 + 0.02, h + tank_h],
        Class::Body,
    );
    let lid_d = d - tank_d - 0.02;
    let l = lid(
        "lid",
        [back - tank_d - 0.01, 0.0, h + 0.001],
        lid_d,
        w - 0.01,
        0.02,
        0.05,
        Handle::draw(r, 0.10, 0.16),
        1.65,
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
            density_kg_m3: 1500.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::ENAMEL,
            front_rgba: colours::ENAMEL,
        },
        free_base: false,
    }
}
