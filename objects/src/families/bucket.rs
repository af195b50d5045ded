//! Bucket (250–300 mm diameter, 250–300 mm high) with a bail handle pivoting on its rim: the bail
//! starts lying on the far side and is raised upright. A grip on the bail's bar gives the jaw a
//! hold.

use super::parts::{Dyn, Handle};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Joint, Look, PartDecl};
use crate::model::JointType;

/// Generate one bucket.
pub fn generate(r: &mut Rng) -> Generated {
    let rad = r.p("radius_m", 0.12, 0.15);
    let h = r.p("height_m", 0.25, 0.30);
    let bail_h = r.p("bail_height_m", 0.15, 0.20);
    let lying = r.p("bail_rest_angle_rad", 1.15, 1.35);
    let mut root = Body::new("base", [0.0; 3]);
    root.cylinder("body", [0.0, 0.0, 0.0], [0.0, 0.0, h], rad, Class::Body);
    for (i, y) in [-1.0, 1.0].iter().enumerate() {
        root.span(
            &format!("ear{i}"),
            [-0.015, y * rad - 0.01, h - 0.04],
            [0.015, y * rad + 0.01, h - 0.005],
            Class::Body,
        );
    }
    // The bail: upright at q = 0, arms at y = ±(rad + 0.015); the joint range runs from lying
    // (q = lying, toward +x) to upright (q = 0). Closed = lying.
    let pivot = [0.0, 0.0, h - 0.02];
    let mut bail = Body::new("bail", pivot);
    bail.joint = Some(Joint {
        name: "bail_joint".into(),
        kind: JointType::Revolute,
        axis: [0.0, 1.0, 0.0],
        range: (0.0, lying),
        damping: r.u(0.05, 0.2),
        frictionloss: r.u(0.02, 0.1),
    });
    let arm = rad + 0.015;
    for (i, y) in [-1.0, 1.0].iter().enumerate() {
        bail.capsule(
            &format!("bail_arm{i}"),
            [0.0, y * arm, 0.0],
            [0.0, y * arm * 0.6, bail_h],
            0.005,
            Class::Handle,
        );
    }
    bail.capsule(
        "bail_bar",
        [0.0, -arm * 0.6, bail_h],
        [0.0, arm * 0.6, bail_h],
        0.008,
        Class::Handle,
    );
    let hnd = Handle::draw(r, 0.07, 0.10);
    // Grip standing out of the bail's plane on its −x side (up while the bail lies on +x).
    bail.bar_handle(
        "bail_grip",
        [-0.008, 0.0, bail_h],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        hnd.length,
        hnd.radius,
        hnd.standoff,
    );
    let (s, c) = lying.sin_cos();
    // Grip centre at q = lying: rotate (−standoff − 0.008, 0, bail_h) about +y by `lying`.
    let g = [-hnd.standoff - 0.008, 0.0, bail_h];
    let handle = [
        pivot[0] + c * g[0] + s * g[2],
        0.0,
        pivot[2] - s * g[0] + c * g[2],
    ];
    root.child(bail);
    let _ = Dyn::hinge;
    Generated {
        root,
        parts: vec![PartDecl {
            name: "bail".into(),
            body: "bail".into(),
            joint: "bail_joint".into(),
            joint_type: JointType::Revolute,
            closed: lying,
            open: 0.0,
        }],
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
