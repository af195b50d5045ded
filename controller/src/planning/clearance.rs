//! Clearance along a planned path, checked against observed points.
//!
//! * **Gripper:** the gripper behind the fingers (its base, the hand flange and the wrist) is
//!   modelled by a few spheres in the end-effector frame (x, jaw = y, approach = z, origin at the
//!   grasp point), checked against everything except the part being moved. The fingers
//!   themselves are left out: they close around the handle, next to the part's own surface.
//! * **Arm links:** the upper arm and forearm are modelled by spheres in their body frames
//!   ([`ArmModel`]), placed by the chain's forward kinematics at each waypoint's joint solution,
//!   and checked against the object's static points and the part's points moved along with the
//!   grasp (a door swinging towards the forearm).
//!
//! A waypoint is clear when no point lies inside any sphere.

use nalgebra::{Isometry3, Vector3};

use crate::kinematics::KinematicChain;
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

/// One sphere of an arm link, in that link's body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkSphere {
    /// Body name in the robot description.
    pub body: &'static str,
    /// Centre in the body frame [m].
    pub centre_m: [f64; 3],
    /// Radius [m].
    pub radius_m: f64,
}

const fn link_sphere(body: &'static str, z_m: f64, radius_m: f64) -> LinkSphere {
    LinkSphere {
        body,
        centre_m: [0.0, 0.0, z_m],
        radius_m,
    }
}

/// The Sawyer's upper arm (l2, l3) and forearm (l4) from the collision geoms of
/// robots/sawyer/sawyer.xml, each padded by 10 mm:
/// * `right_l2_collision`, a cylinder of radius 60 mm from z = −90 to 250 mm, as seven spheres of
///   70 mm 60 mm apart (they cover the cylinder's full radius);
/// * `right_l3_collision`, a sphere of 60 mm at (0, −10, −120) mm;
/// * `right_l4_collision`, a cylinder of radius 45 mm from z = −40 to 260 mm, as seven spheres of
///   55 mm 50 mm apart, and `right_l4_2_collision`, a sphere of 60 mm at (0, 10, 260) mm.
///
/// The wrist (l5, l6) and the hand lie along the approach axis behind the gripper, which
/// [`SAWYER_GRIPPER`] covers.
pub const SAWYER_ARM: [LinkSphere; 16] = [
    link_sphere("right_l2", -0.09, 0.07),
    link_sphere("right_l2", -0.03, 0.07),
    link_sphere("right_l2", 0.03, 0.07),
    link_sphere("right_l2", 0.09, 0.07),
    link_sphere("right_l2", 0.15, 0.07),
    link_sphere("right_l2", 0.21, 0.07),
    link_sphere("right_l2", 0.25, 0.07),
    LinkSphere {
        body: "right_l3",
        centre_m: [0.0, -0.01, -0.12],
        radius_m: 0.07,
    },
    link_sphere("right_l4", -0.04, 0.055),
    link_sphere("right_l4", 0.01, 0.055),
    link_sphere("right_l4", 0.06, 0.055),
    link_sphere("right_l4", 0.11, 0.055),
    link_sphere("right_l4", 0.16, 0.055),
    link_sphere("right_l4", 0.21, 0.055),
    link_sphere("right_l4", 0.26, 0.055),
    LinkSphere {
        body: "right_l4",
        centre_m: [0.0, 0.01, 0.26],
        radius_m: 0.07,
    },
];

/// Arm-link spheres bound to the bodies of one kinematic chain.
#[derive(Debug, Clone)]
pub struct ArmModel {
    /// (index into the chain's bodies, sphere).
    spheres: Vec<(usize, LinkSphere)>,
}

impl ArmModel {
    /// Bind `spheres` to `chain`; `None` when a sphere's body is not on the chain (another robot).
    pub fn new(chain: &KinematicChain, spheres: &[LinkSphere]) -> Option<Self> {
        let bound = spheres
            .iter()
            .map(|s| {
                chain
                    .links()
                    .iter()
                    .position(|l| l.body == s.body)
                    .map(|i| (i, *s))
            })
            .collect::<Option<Vec<_>>>()?;
        Some(ArmModel { spheres: bound })
    }

    /// Whether any of `points` lies inside a sphere, with the chain's body frames `frames`
    /// (from [`KinematicChain::body_frames_into`]).
    pub fn hits(&self, frames: &[Isometry3<f64>], points: &[Vector3<f64>]) -> bool {
        self.spheres.iter().any(|(b, s)| {
            let Some(f) = frames.get(*b) else {
                return false;
            };
            let c = f * nalgebra::Point3::from(s.centre_m);
            let r2 = s.radius_m * s.radius_m;
            points.iter().any(|p| (p - c.coords).norm_squared() < r2)
        })
    }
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
