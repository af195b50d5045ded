//! Window in a wall section: a casement sash hinged on the left, or a sash sliding sideways in
//! its frame, drawn per instance (sashes 450–700 mm wide and high).

use super::parts::{Dyn, Handle, sliding_panel, vertical_door};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one window.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("sash_width_m", 0.45, 0.60);
    let h = r.p("sash_height_m", 0.45, 0.65);
    let sill = r.p("sill_height_m", 0.55, 0.65);
    let sliding = r.coin("sliding", 0.5);
    let f = 0.05;
    let mut root = Body::new("base", [0.0; 3]);
    let span_w = if sliding { 2.0 * w } else { w };
    let hw = span_w / 2.0;
    // Wall below and around the opening.
    root.span(
        "wall_below",
        [0.0, -hw - f, 0.0],
        [0.12, hw + f, sill],
        Class::Body,
    );
    root.span(
        "frame_left",
        [0.0, -hw - f, sill],
        [0.12, -hw, sill + h + 0.01],
        Class::Body,
    );
    root.span(
        "frame_right",
        [0.0, hw, sill],
        [0.12, hw + f, sill + h + 0.01],
        Class::Body,
    );
    root.span(
        "frame_top",
        [0.0, -hw - f, sill + h + 0.01],
        [0.12, hw + f, sill + h + 0.01 + f],
        Class::Body,
    );
    let (part, motion) = if sliding {
        // Fixed pane on the right half, the sash on the left half slides right behind... in front
        // of it (toward −x), so it never collides.
        root.span(
            "fixed_pane",
            [0.05, 0.0, sill],
            [0.07, hw, sill + h],
            Class::Body,
        );
        let travel = w * 0.9;
        let p = sliding_panel(
            "sash",
            [0.0, -w / 2.0, sill + h / 2.0 + 0.005],
            (w - 0.004, h - 0.004),
            0.03,
            [0.0, 1.0, 0.0],
            -w / 2.0 + 0.07,
            Handle::draw(r, 0.12, 0.16),
            travel,
            r.p("goal_m", 0.3, travel.min(0.4)),
            Dyn::slide(r),
        );
        (p, Motion::Slide)
    } else {
        let p = vertical_door(
            "sash",
            [-0.001, -w / 2.0, sill + 0.005],
            w - 0.002,
            h - 0.004,
            0.04,
            (h - 0.004) / 2.0,
            Handle::draw(r, 0.10, 0.14),
            r.p("sash_range_rad", 1.6, 1.8),
            r.p("goal_rad", 1.3, 1.57),
            Dyn::hinge(r),
        );
        (p, Motion::VerticalDoor)
    };
    let handle = part.handle;
    root.child(part.body);
    Generated {
        root,
        parts: vec![part.decl],
        target: "sash".into(),
        handle,
        motion,
        look: Look {
            density_kg_m3: 500.0,
            front_density_kg_m3: 400.0,
            body_rgba: colours::ENAMEL,
            front_rgba: colours::GLASS,
        },
        free_base: false,
    }
}
