//! The direction of one step along the flow at the grasp, guided by how the held gripper moved
//! during the last step (`ControllerConfig::flow_step_motion_weight`).
//!
//! Under the Cartesian compliance the held gripper goes where the part lets it: a step commanded
//! along a flow predicted a few tens of degrees off the part's motion moves it only by the
//! projection onto that motion, and the rest of the step loads the joint. The measured motion of
//! the last step is the part's own motion at the grasp (its tangent, for small steps), so the
//! next step leans towards it.

use nalgebra::Vector3;

/// The unit direction of the next step: normalise((1 − w) f̂ + w m̂), with f̂ = `flow_dir`
/// (unit) and m̂ the unit direction of `last_motion_m`, the gripper's measured motion during the
/// last step [m]. f̂ itself when there is no such motion, when `weight` is 0, or when the motion
/// runs against f̂ (a part pushed back, not one that opens along another direction).
pub fn guided_step_direction(
    flow_dir: &Vector3<f64>,
    last_motion_m: Option<&Vector3<f64>>,
    weight: f64,
) -> Vector3<f64> {
    match last_motion_m.and_then(|m| m.try_normalize(1e-12)) {
        Some(m) if weight > 0.0 && m.dot(flow_dir) > 0.0 => ((1.0 - weight) * flow_dir
            + weight * m)
            .try_normalize(1e-12)
            .unwrap_or(*flow_dir),
        _ => *flow_dir,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn when_there_is_no_motion_or_no_weight_expect_the_flow() {
        let f = Vector3::new(1.0, 0.0, 0.0);
        let m = Vector3::new(0.0, 0.01, 0.0);
        assert_eq!(guided_step_direction(&f, None, 0.5), f);
        assert_eq!(guided_step_direction(&f, Some(&m), 0.0), f);
    }

    #[test]
    fn when_the_part_moved_off_the_flow_expect_the_step_turned_halfway_towards_its_motion() {
        let f = Vector3::new(1.0, 0.0, 0.0);
        let m = Vector3::new(0.0, 0.01, 0.0) + 0.0 * f;
        // Perpendicular motion: no positive dot product, the flow is kept.
        assert_eq!(guided_step_direction(&f, Some(&m), 0.5), f);
        // 60° off the flow, 7 mm: w = 0.5 bisects the two, w = 1 follows the motion.
        let m = 0.007 * Vector3::new(0.5, 3f64.sqrt() / 2.0, 0.0);
        let d = guided_step_direction(&f, Some(&m), 0.5);
        assert!((d.norm() - 1.0).abs() < 1e-12);
        assert!((d.angle(&f).to_degrees() - 30.0).abs() < 1e-9, "{d}");
        let d = guided_step_direction(&f, Some(&m), 1.0);
        assert!((d - m.normalize()).norm() < 1e-12);
    }

    #[test]
    fn when_the_part_was_pushed_back_expect_the_flow() {
        let f = Vector3::new(1.0, 0.0, 0.0);
        let m = Vector3::new(-0.01, 0.002, 0.0);
        assert_eq!(guided_step_direction(&f, Some(&m), 0.5), f);
    }
}
