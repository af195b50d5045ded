//! Table with a drawer under its top (desks: 600–900 mm wide, 500–700 mm deep, 720–760 mm high).

use super::parts::{Dyn, Handle, drawer};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one table.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("width_m", 0.60, 0.90);
    let d = r.p("depth_m", 0.50, 0.70);
    let h = r.p("height_m", 0.72, 0.76);
    let apron = r.p("apron_height_m", 0.10, 0.14);
    let top_t = 0.025;
    let leg = 0.025;
    let mut root = Body::new("base", [0.0; 3]);
    root.span(
        "top",
        [-d / 2.0, -w / 2.0, h - top_t],
        [d / 2.0, w / 2.0, h],
        Class::Body,
    );
    for (i, (x, y)) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
        .iter()
        .enumerate()
    {
        let (cx, cy) = (x * (d / 2.0 - leg - 0.02), y * (w / 2.0 - leg - 0.02));
        root.span(
            &format!("leg{i}"),
            [cx - leg, cy - leg, 0.0],
            [cx + leg, cy + leg, h - top_t],
            Class::Body,
        );
    }
    let dw = (w * 0.5).min(0.45);
    let z0 = h - top_t - apron;
    // Apron around the drawer opening, drawer guides under the top.
    let front = -d / 2.0 + 0.02;
    root.span(
        "apron_left",
        [front, -w / 2.0 + 0.02, z0],
        [front + 0.02, -dw / 2.0 - 0.005, h - top_t],
        Class::Body,
    );
    root.span(
        "apron_right",
        [front, dw / 2.0 + 0.005, z0],
        [front + 0.02, w / 2.0 - 0.02, h - top_t],
        Class::Body,
    );
    root.span(
        "apron_back",
        [d / 2.0 - 0.04, -w / 2.0 + 0.02, z0],
        [d / 2.0 - 0.02, w / 2.0 - 0.02, h - top_t],
        Class::Body,
    );
    root.span(
        "guide",
        [front, -dw / 2.0 - 0.005, z0 - 0.01],
        [d / 2.0 - 0.04, dw / 2.0 + 0.005, z0],
        Class::Body,
    );
    let box_d = d - 0.08;
    let p = drawer(
        "drawer",
        [front - 0.001, 0.0, z0 + 0.002],
        [box_d, dw - 0.01, apron - 0.01],
        (dw + 0.02, apron - 0.004),
        0.018,
        Handle::draw(r, 0.12, 0.18),
        box_d - 0.05,
        r.p("goal_m", 0.22, (box_d - 0.08).min(0.32)),
        Dyn::slide(r),
    );
    let handle = p.handle;
    root.child(p.body);
    Generated {
        root,
        parts: vec![p.decl],
        target: "drawer".into(),
        handle,
        motion: Motion::Drawer,
        look: Look {
            density_kg_m3: 600.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::WOOD,
            front_rgba: colours::FRONT,
        },
        free_base: false,
    }
}
