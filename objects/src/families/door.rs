//! Room door in its frame: leaf 600–800 mm wide and 1.9–2.0 m high (interior door leaves are
//! typically 610–860 mm by 1.98–2.03 m), hinged on the left, lever-height handle at about 1.0 m;
//! opened to 46–53° (the robot's pedestal stands in the way of a wider swing).

use super::parts::{Dyn, Handle, vertical_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one door.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("leaf_width_m", 0.60, 0.75);
    let h = r.p("leaf_height_m", 1.90, 2.00);
    let t = r.p("leaf_thickness_m", 0.035, 0.045);
    let frame = 0.06;
    let mut root = Body::new("base", [0.0; 3]);
    // Frame: two jambs and a head on a floor plate, wall stubs behind.
    let hw = w / 2.0 + 0.004;
    root.span(
        "sill",
        [-0.05, -hw - frame, 0.0],
        [0.05, hw + frame, 0.01],
        Class::Body,
    );
    root.span(
        "jamb_left",
        [-0.05, -hw - frame, 0.0],
        [0.05, -hw, h + 0.01],
        Class::Body,
    );
    root.span(
        "jamb_right",
        [-0.05, hw, 0.0],
        [0.05, hw + frame, h + 0.01],
        Class::Body,
    );
    root.span(
        "head",
        [-0.05, -hw - frame, h + 0.01],
        [0.05, hw + frame, h + 0.01 + frame],
        Class::Body,
    );
    root.span(
        "stop",
        [0.0, -hw, h - 0.01],
        [0.05, hw, h + 0.01],
        Class::Body,
    );
    let handle_z = r.p("handle_height_m", 0.95, 1.05) - 0.012;
    let door = vertical_door(
        "door",
        [-0.001 - 0.0, -w / 2.0, 0.012],
        w,
        h - 0.02,
        t,
        handle_z,
        Handle::draw(r, 0.12, 0.16),
        r.p("door_range_rad", 1.6, 1.9),
        // Beyond about 57° the leaf's bottom edge meets the robot's pedestal feet in this
        // placement: the goal stays short of that.
        r.p("goal_rad", 0.80, 0.92),
        Dyn {
            damping: r.u(0.5, 1.5),
            frictionloss: r.u(0.2, 0.6),
        },
    );
    let handle = door.handle;
    root.child(door.body);
    Generated {
        root,
        parts: vec![door.decl],
        target: "door".into(),
        handle,
        motion: Motion::VerticalDoor,
        look: Look {
            density_kg_m3: 350.0,
            // Hollow-core leaf: 10–15 kg for this size.
            front_density_kg_m3: 250.0,
            body_rgba: colours::WOOD,
            front_rgba: colours::FRONT,
        },
        free_base: false,
    }
}
