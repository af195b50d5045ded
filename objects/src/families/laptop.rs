//! Laptop: a 300–360 × 210–250 mm base with the screen lid hinged at its back edge. The lid has a
//! grip bar on top near its front edge so the parallel jaw can hold it.
//!
//! The compact variant ([`generate_compact`], training data only) is a pocket-sized clamshell
//! (a travel mirror, a game console, a handheld organiser): 80–160 mm across, 90–180 mm deep.

use super::parts::{Dyn, Handle, lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// A clamshell's drawn sizes: base width, depth and thickness, and the lid's handle inset from
/// its front edge [m], its handle, its joint range and goal [rad] and its joint dynamics.
struct Clamshell {
    width: f64,
    depth: f64,
    base_h: f64,
    handle_in: f64,
    handle: Handle,
    range: f64,
    goal: f64,
    d: Dyn,
}

/// A base with a lid as large as it hinged at its back edge.
fn build(c: Clamshell, look: Look) -> Generated {
    let (w, d) = (c.width, c.depth);
    let mut root = Body::new("base", [0.0; 3]);
    root.span(
        "base",
        [-d / 2.0, -w / 2.0, 0.0],
        [d / 2.0, w / 2.0, c.base_h],
        Class::Body,
    );
    let l = lid(
        "lid",
        [d / 2.0, 0.0, c.base_h + 0.001],
        d,
        w,
        0.008,
        c.handle_in,
        c.handle,
        c.range,
        c.goal,
        c.d,
    );
    let handle = l.handle;
    root.child(l.body);
    Generated {
        root,
        parts: vec![l.decl],
        target: "lid".into(),
        handle,
        motion: Motion::Lid,
        look,
        free_base: false,
    }
}

/// Generate one pocket-sized clamshell: the lid as large as the base, hinged at its back edge,
/// with a slim grip bar across most of its width.
pub fn generate_compact(r: &mut Rng) -> Generated {
    // Draw order: sizes, handle inset, bar, range, goal, dynamics.
    let width = r.p("width_m", 0.08, 0.16);
    let depth = r.p("depth_m", 0.09, 0.18);
    let base_h = r.p("base_thickness_m", 0.010, 0.018);
    let handle_in = r.u(0.025, 0.035);
    let handle = Handle {
        length: width * r.u(0.6, 0.8),
        radius: r.u(0.006, 0.008),
        standoff: r.u(0.025, 0.03),
    };
    let range = r.u(2.0, 2.6);
    let goal = r.p("goal_rad", 1.3, 1.6);
    let d = Dyn {
        damping: r.u(0.02, 0.1),
        frictionloss: r.u(0.01, 0.05),
    };
    let c = Clamshell {
        width,
        depth,
        base_h,
        handle_in,
        handle,
        range,
        goal,
        d,
    };
    build(
        c,
        Look {
            density_kg_m3: 1500.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::PLASTIC,
            front_rgba: colours::STEEL,
        },
    )
}

/// Generate one laptop.
pub fn generate(r: &mut Rng) -> Generated {
    // Draw order: sizes, bar, goal, dynamics.
    let width = r.p("width_m", 0.30, 0.36);
    let depth = r.p("depth_m", 0.21, 0.25);
    let base_h = r.p("base_thickness_m", 0.015, 0.022);
    let handle = Handle::draw(r, 0.08, 0.14);
    let goal = r.p("goal_rad", 1.4, 1.6);
    let d = Dyn {
        damping: r.u(0.1, 0.3),
        frictionloss: r.u(0.1, 0.3),
    };
    let c = Clamshell {
        width,
        depth,
        base_h,
        handle_in: 0.04,
        handle,
        range: 2.0,
        goal,
        d,
    };
    build(
        c,
        Look {
            density_kg_m3: 1200.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::STEEL,
            front_rgba: colours::PLASTIC,
        },
    )
}
