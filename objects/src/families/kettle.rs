//! Kettle: a cylindrical body (150–200 mm diameter, 180–240 mm high) with a carrying handle at the
//! back and a hinged lid on top.
//!
//! The lift-off variant ([`generate_lift`], training data only) is a stovetop kettle whose lid
//! lifts straight up by its knob bar. The bail variant ([`generate_bail`], training data only) is
//! a camping kettle whose carrying bail, pivoting on the rim, lies on one side and is raised upright.

use super::parts::{Dyn, Handle, bail, bail_ears, lid, lift_lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one kettle.
pub fn generate(r: &mut Rng) -> Generated {
    build(r, false)
}

/// Generate one stovetop kettle with a lift-off lid (the target).
pub fn generate_lift(r: &mut Rng) -> Generated {
    build(r, true)
}

/// Generate one camping kettle with a bail (the target) pivoting on its rim: 150–200 mm
/// diameter, the bail 90–140 mm high, lying 60–75° toward +x at rest.
pub fn generate_bail(r: &mut Rng) -> Generated {
    let rad = r.p("radius_m", 0.075, 0.10);
    let h = r.p("height_m", 0.18, 0.24);
    let bail_h = r.p("bail_height_m", 0.09, 0.14);
    let lying = r.p("bail_rest_angle_rad", 1.05, 1.30);
    let mut root = Body::new("base", [0.0; 3]);
    root.cylinder("body", [0.0, 0.0, 0.0], [0.0, 0.0, h], rad, Class::Body);
    root.cylinder(
        "cap",
        [0.0, 0.0, h],
        [0.0, 0.0, h + 0.012],
        rad * 0.5,
        Class::Body,
    );
    root.capsule(
        "spout",
        [0.0, rad - 0.01, h * 0.5],
        [0.0, rad + 0.04, h * 0.7],
        0.012,
        Class::Body,
    );
    bail_ears(&mut root, rad, 0.012, 0.008, (h - 0.03, h - 0.004));
    let d = Dyn {
        damping: r.u(0.05, 0.2),
        frictionloss: r.u(0.02, 0.1),
    };
    let hnd = Handle::draw(r, 0.05, 0.08);
    let b = bail(
        "bail",
        [0.0, 0.0, h - 0.015],
        rad + 0.012,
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
            density_kg_m3: 800.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::STEEL,
            front_rgba: colours::PLASTIC,
        },
        free_base: false,
    }
}

fn build(r: &mut Rng, lift: bool) -> Generated {
    let rad = r.p("radius_m", 0.075, 0.10);
    let h = r.p("height_m", 0.18, 0.24);
    let lid_d = r.p("lid_size_m", 0.10, 0.13);
    let mut root = Body::new("base", [0.0; 3]);
    root.cylinder("body", [0.0, 0.0, 0.0], [0.0, 0.0, h], rad, Class::Body);
    root.capsule(
        "grip_top",
        [rad - 0.01, 0.0, h - 0.02],
        [rad + 0.07, 0.0, h - 0.05],
        0.012,
        Class::Body,
    );
    root.capsule(
        "grip_back",
        [rad + 0.07, 0.0, h - 0.05],
        [rad + 0.05, 0.0, 0.05],
        0.012,
        Class::Body,
    );
    root.capsule(
        "spout",
        [-rad + 0.01, 0.0, h * 0.5],
        [-rad - 0.04, 0.0, h * 0.7],
        0.012,
        Class::Body,
    );
    // Draw order as the hinged lid has always drawn: handle, goal, damping, friction.
    let grip = Handle::draw(r, 0.05, 0.07);
    let goal = if lift {
        r.p("goal_m", 0.12, 0.18)
    } else {
        r.p("goal_rad", 1.3, 1.5)
    };
    let d = Dyn {
        damping: r.u(0.05, 0.2),
        frictionloss: r.u(0.02, 0.1),
    };
    let (l, motion) = if lift {
        let top = [0.0, 0.0, h + 0.001];
        let l = lift_lid("lid", top, (lid_d, lid_d), 0.012, grip, 0.3, goal, d);
        (l, Motion::Lift)
    } else {
        let hinge = [lid_d / 2.0, 0.0, h + 0.001];
        let l = lid("lid", hinge, lid_d, lid_d, 0.012, 0.035, grip, 1.9, goal, d);
        (l, Motion::Lid)
    };
    let handle = l.handle;
    root.child(l.body);
    Generated {
        root,
        parts: vec![l.decl],
        target: "lid".into(),
        handle,
        motion,
        look: Look {
            density_kg_m3: 800.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::STEEL,
            front_rgba: colours::PLASTIC,
        },
        free_base: false,
    }
}
