//! Storage furniture: a cabinet on a plinth with one to three drawers stacked at the top and a
//! door below (kitchen base units are 850 mm high and 300–900 mm wide; EN 1116 coordinating
//! sizes) on a 80–150 mm plinth. The target is one of its parts, drawn per instance.
//!
//! The flap variant ([`generate_flap`], training data only) has a flap below the drawers that
//! drops down on a hinge at its bottom edge instead of the side-hinged door (bureau and sideboard
//! flaps); the flap is its target.

use super::parts::{Dyn, Handle, carcass, drawer, dropdown_door, vertical_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one piece of storage furniture.
pub fn generate(r: &mut Rng) -> Generated {
    build(r, false)
}

/// Generate one piece of storage furniture with a drop-down flap below its drawers (the target).
pub fn generate_flap(r: &mut Rng) -> Generated {
    build(r, true)
}

fn build(r: &mut Rng, flap: bool) -> Generated {
    let w = r.p("width_m", 0.50, 0.65);
    let d = r.p("depth_m", 0.40, 0.50);
    let h = r.p("height_m", 0.75, 0.90);
    // A low plinth: the placement stand raises the target handle to the arm, and a tall unit on a
    // high plinth would put its top drawer out of reach.
    let plinth = r.p("plinth_m", 0.08, 0.15);
    let n_drawers = r.int("drawers", 1, 3);
    let drawer_h = r.p("drawer_height_m", 0.12, 0.16);
    let t = 0.018;
    let mut root = Body::new("base", [0.0; 3]);
    root.span(
        "plinth",
        [-d / 2.0 + 0.03, -w / 2.0 + 0.01, 0.0],
        [d / 2.0, w / 2.0 - 0.01, plinth],
        Class::Body,
    );
    carcass(&mut root, "", d, w, h, t, plinth);
    let front = -d / 2.0 - 0.001;
    let top = plinth + h;
    let mut parts = Vec::new();
    let mut handles = Vec::new();
    let mut motions = Vec::new();
    let mut z = top - t;
    for i in 0..n_drawers {
        let z_bottom = z - drawer_h;
        root.span(
            &format!("divider{i}"),
            [-d / 2.0, -w / 2.0 + t, z_bottom - t],
            [d / 2.0 - t, w / 2.0 - t, z_bottom],
            Class::Body,
        );
        let p = drawer(
            &format!("drawer{i}"),
            [front, 0.0, z_bottom + 0.003],
            [d - t - 0.03, w - 2.0 * t - 0.01, drawer_h - 0.02],
            (w - 0.004, drawer_h + t - 0.004),
            t,
            Handle::draw(r, 0.14, 0.20),
            (d - 0.08).min(0.35),
            r.p(&format!("drawer{i}_goal_m"), 0.25, (d - 0.08).min(0.32)),
            Dyn::slide(r),
        );
        handles.push(p.handle);
        motions.push(Motion::Drawer);
        root.child(p.body);
        parts.push(p.decl);
        z = z_bottom - t;
    }
    let door_top = z - 0.002;
    let door_bottom = plinth + 0.004;
    let door_h = door_top - door_bottom;
    let (lower, motion) = if flap {
        let f = dropdown_door(
            "flap",
            [front, 0.0, door_bottom],
            w - 0.004,
            door_h,
            t,
            0.05,
            Handle::draw(r, 0.20, 0.30),
            r.p("flap_range_rad", 1.55, 1.65),
            r.p("goal_rad", 1.0, 1.2),
            Dyn::hinge(r),
        );
        (f, Motion::DropDown)
    } else {
        let door = vertical_door(
            "door",
            [front, -w / 2.0, door_bottom],
            w - 0.004,
            door_h,
            t,
            (door_h * 0.85).min(door_h - 0.08),
            Handle::draw(r, 0.12, 0.16),
            r.p("door_range_rad", 1.6, 1.9),
            1.57,
            Dyn::hinge(r),
        );
        (door, Motion::VerticalDoor)
    };
    handles.push(lower.handle);
    motions.push(motion);
    root.child(lower.body);
    parts.push(lower.decl);
    let k = if flap {
        parts.len() - 1
    } else {
        r.int("target_index", 0, parts.len() - 1)
    };
    Generated {
        root,
        target: parts[k].name.clone(),
        parts,
        handle: handles[k],
        motion: motions[k],
        look: Look {
            density_kg_m3: 600.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::WOOD,
            front_rgba: colours::FRONT,
        },
        free_base: false,
    }
}
