//! Toilet: bowl (about 360–400 mm wide, 570–650 mm deep with the cistern, 400 mm high) with a cistern behind and a
//! seat lid hinged at the back of the bowl, 80–110 mm in front of the cistern.

use super::parts::{Dyn, Handle, lid};
use super::{Generated, Motion, Rng, colours};
use crate::builder::{Body, Class, Look};

/// Generate one toilet.
pub fn generate(r: &mut Rng) -> Generated {
    let w = r.p("bowl_width_m", 0.36, 0.40);
    let d = r.p("bowl_depth_m", 0.57, 0.65);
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
    let handle = Handle::draw(r, 0.10, 0.16);
    let goal = r.p("goal_rad", 1.3, 1.45);
    let dynamics = Dyn::hinge(r);
    // The seat hinge sits in front of the cistern (drawn last, so that the draws above keep their
    // values): near the goal the lid stands almost upright with its handle toward the cistern,
    // and the gripper holding the handle needs this gap.
    let gap = r.p("hinge_gap_m", 0.08, 0.11);
    let lid_d = d - tank_d - gap - 0.01;
    let l = lid(
        "lid",
        [back - tank_d - gap, 0.0, h + 0.001],
        lid_d,
        w - 0.01,
        0.02,
        0.05,
        handle,
        1.65,
        goal,
        dynamics,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::Shape;

    /// Room the gripper needs between the handle bar's axis and the cistern when the lid stands
    /// at its goal: the gripper base reaches 50 mm from the bar along the jaws, plus the bar's
    /// radius (8–11 mm) [m]. With the hinge 10 mm from the cistern (the earlier toilet) the room
    /// was about 0.
    const GRIPPER_ROOM_M: f64 = 0.06;

    #[test]
    fn when_the_lid_is_at_its_goal_expect_room_for_the_gripper_before_the_cistern() {
        for seed in 0..200 {
            let g = generate(&mut Rng::new(seed));
            let cistern_front_x = g
                .root
                .geoms
                .iter()
                .find_map(|geom| match (&geom.name[..], &geom.shape) {
                    ("cistern", Shape::Box { pos, half }) => Some(pos[0] - half[0]),
                    _ => None,
                })
                .expect("a cistern box");
            let lid = g
                .root
                .children
                .iter()
                .find(|b| b.name == "lid")
                .expect("a lid body");
            let goal = g.parts[0].open;
            // Opening turns the lid about +y at its hinge (the lid body's origin).
            let (dx, dz) = (g.handle[0] - lid.pos[0], g.handle[2] - lid.pos[2]);
            let handle_x_at_goal = lid.pos[0] + dx * goal.cos() + dz * goal.sin();
            let room = cistern_front_x - handle_x_at_goal;
            assert!(
                room >= GRIPPER_ROOM_M,
                "seed {seed}: {room:.3} m between the handle and the cistern at the goal"
            );
        }
    }
}
