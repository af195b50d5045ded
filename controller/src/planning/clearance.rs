//! Gripper clearance along a planned path, checked against the observed points of everything
//! except the part being moved.
//!
//! The gripper behind the fingers (its base, the hand flange and the wrist) is modelled by a few
//! spheres in the end-effector frame (x, jaw = y, approach = z, origin at the grasp point). A
//! waypoint is clear when no obstacle point lies inside any sphere. The fingers themselves are left
//! out: they close around the handle, next to the part's own surface.

use nalgebra::Vector3;

use crate::planning::trajectory::Waypoint;

/// One sphere of the gripper model, in the end-effector frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodySphere {
    /// Centre in the end-effector frame [m].
    pub centre_m: [f64; 3],
    /// Radius [m].
    pub radius_m: f64,
}

/// The Rethink electric gripper on the Sawyer's hand (robots/sawyer/sawyer.xml): the base
/// cylinder (radius 29 mm, 100 mm long across the jaws) 95 mm behind the grasp point, the hand
/// flange (radius 35 mm) at 135 mm, and the wrist links (l6, l5) out to 350 mm, taken as lying
/// along the approach axis. Radii are padded by 5 mm.
pub const SAWYER_GRIPPER: [BodySphere; 7] = [
    BodySphere {
        centre_m: [0.0, -0.035, -0.095],
        radius_m: 0.034,
    },
    BodySphere {
        centre_m: [0.0, 0.0, -0.095],
        radius_m: 0.034,
    },
    BodySphere {
        centre_m: [0.0, 0.035, -0.095],
        radius_m: 0.034,
    },
    BodySphere {
        centre_m: [0.0, 0.0, -0.135],
        radius_m: 0.040,
    },
    BodySphere {
        centre_m: [0.0, 0.0, -0.200],
        radius_m: 0.050,
    },
    BodySphere {
        centre_m: [0.0, 0.0, -0.270],
        radius_m: 0.055,
    },
    BodySphere {
        centre_m: [0.0, 0.0, -0.350],
        radius_m: 0.060,
    },
];

/// Number of leading waypoints of `path` at which the gripper `body` is clear of `obstacles`
/// (`path.len()` when the whole path is clear).
pub fn clear_prefix(path: &[Waypoint], body: &[BodySphere], obstacles: &[Vector3<f64>]) -> usize {
    for (i, w) in path.iter().enumerate() {
        let hit = body.iter().any(|s| {
            let c = w.position + w.rotation * Vector3::from(s.centre_m);
            let r2 = s.radius_m * s.radius_m;
            obstacles.iter().any(|p| (p - c).norm_squared() < r2)
        });
        if hit {
            return i;
        }
    }
    path.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn pointing_down_at(p: [f64; 3]) -> Waypoint {
        // Approach (z) pointing down: rotate π about x.
        Waypoint {
            position: Vector3::from(p),
            rotation: Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        }
    }

    #[test]
    fn when_an_obstacle_sits_behind_the_fingers_expect_the_path_to_stop_there() {
        let path: Vec<Waypoint> = (0..5)
            .map(|i| pointing_down_at([0.1 * i as f64, 0.0, 0.0]))
            .collect();
        // The gripper base is 95 mm above the grasp point when pointing down.
        let obstacle = vec![Vector3::new(0.3, 0.0, 0.095)];
        assert_eq!(clear_prefix(&path, &SAWYER_GRIPPER, &obstacle), 3);
    }

    #[test]
    fn when_obstacles_lie_below_the_grasp_point_expect_the_whole_path_clear() {
        let path: Vec<Waypoint> = (0..5)
            .map(|i| pointing_down_at([0.1 * i as f64, 0.0, 0.0]))
            .collect();
        // A table surface 2 cm below the fingertips.
        let table: Vec<Vector3<f64>> = (0..50)
            .map(|k| Vector3::new(-0.1 + 0.012 * k as f64, 0.0, -0.02))
            .collect();
        assert_eq!(clear_prefix(&path, &SAWYER_GRIPPER, &table), 5);
    }
}
