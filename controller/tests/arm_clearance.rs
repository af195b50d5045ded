//! Arm-link clearance when the grasp's arm configuration is chosen (`check_arm_links`): points
//! of the object where the forearm of the first choice would be make the controller pick an arm
//! configuration whose upper arm and forearm are clear of them.

mod common;

use flowbot_controller::articulation::ArticulationType;
use flowbot_controller::perception::{Perception, PerceptionError, PerceptionInput, Prediction};
use flowbot_controller::planning::{ArmModel, SAWYER_ARM};
use flowbot_controller::runtime::{ControllerConfig, Phase, TickStatus};
use nalgebra::{Isometry3, Point3, Vector3};

/// The panel's part points slide along x (+1: away from the robot, −1: towards it); the other
/// points do not move.
struct Slide(f64);

impl Perception for Slide {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        Ok(Prediction {
            flow: input
                .mask
                .iter()
                .map(|&m| if m { [self.0, 0.0, 0.0] } else { [0.0; 3] })
                .collect(),
            projection: vec![[0.0; 3]; input.points.len()],
            kind: Some(ArticulationType::Prismatic),
        })
    }
    fn name(&self) -> &str {
        "slide"
    }
}

/// What a run with perfect tracking gives.
struct Run {
    /// Arm configuration when the gripper starts closing on the handle.
    grasp: [f64; 7],
    /// Whether the arm ever met the points, the part's points carried with the gripper after
    /// the grasp (checked every 10 ms).
    arm_met_points: bool,
}

/// `fraction`: the configuration's `arm_check_fraction`.
fn run_with(
    direction: f64,
    check_arm_links: bool,
    fraction: f64,
    pts: &[[f64; 3]],
    mask: &[bool],
) -> Run {
    let (mut ctrl, mut state) = common::started(ControllerConfig {
        check_arm_links,
        arm_check_fraction: fraction,
        ..Default::default()
    });
    let mut perception = Slide(direction);
    let chain = common::sawyer().chain;
    let arm = ArmModel::new(&chain, &SAWYER_ARM).unwrap();
    let mut frames = Vec::new();
    let mut grasp: Option<([f64; 7], Vector3<f64>)> = None;
    let mut arm_met_points = false;
    for tick in 0..200_000 {
        if grasp.is_none() && ctrl.phase() == Phase::Grasp {
            let at = chain
                .forward(&state.position_rad)
                .unwrap()
                .translation
                .vector;
            grasp = Some((state.position_rad, at));
        }
        if let Some((_, at)) = grasp
            && tick % 10 == 0
            && matches!(ctrl.phase(), Phase::Articulate | Phase::Replan)
        {
            let moved = chain
                .forward(&state.position_rad)
                .unwrap()
                .translation
                .vector
                - at;
            let now: Vec<Vector3<f64>> = pts
                .iter()
                .zip(mask)
                .map(|(p, m)| Vector3::from(*p) + if *m { moved } else { Vector3::zeros() })
                .collect();
            chain
                .body_frames_into(&state.position_rad, &mut frames)
                .unwrap();
            arm_met_points |= arm.hits(&frames, &now);
        }
        let (cmd, status) = ctrl.tick(&state);
        match status {
            TickStatus::Fault(r) => {
                panic!("fault {r:?}: {:?}", ctrl.fault().map(|f| f.detail.clone()))
            }
            TickStatus::Done => break,
            TickStatus::NeedsService => {
                let input = PerceptionInput {
                    points: pts,
                    mask,
                    camera_position: common::CAMERA_M,
                };
                ctrl.service(&state, &mut perception, Some(input)).unwrap();
            }
            TickStatus::Running => {}
        }
        common::track_perfectly(&mut state, &cmd);
    }
    let (grasp, _) = grasp.expect("the grasp was never reached");
    Run {
        grasp,
        arm_met_points,
    }
}

/// A run where an arm contact anywhere on a candidate's path counts.
fn run(direction: f64, check_arm_links: bool, pts: &[[f64; 3]], mask: &[bool]) -> Run {
    run_with(direction, check_arm_links, 1.0, pts, mask)
}

/// World centres of the arm's spheres at `q`.
fn sphere_centres(q: &[f64; 7]) -> Vec<(Vector3<f64>, f64)> {
    let robot = common::sawyer();
    let mut frames: Vec<Isometry3<f64>> = Vec::new();
    robot.chain.body_frames_into(q, &mut frames).unwrap();
    SAWYER_ARM
        .iter()
        .map(|s| {
            let b = robot
                .chain
                .links()
                .iter()
                .position(|l| l.body == s.body)
                .unwrap();
            ((frames[b] * Point3::from(s.centre_m)).coords, s.radius_m)
        })
        .collect()
}

#[test]
fn when_object_points_lie_where_the_forearm_would_be_expect_another_arm_configuration() {
    // Pushed away, the part moves away from the arm: the check changes nothing by itself.
    let (mut pts, mut mask) = common::panel_with_handle();
    let first = run(1.0, true, &pts, &mask).grasp;
    assert_eq!(first, run(1.0, false, &pts, &mask).grasp);
    // A cluster of static object points around the middle of that choice's forearm.
    let (mid, _) = sphere_centres(&first)[11];
    for dx in [-0.01, 0.0, 0.01] {
        for dy in [-0.01, 0.0, 0.01] {
            pts.push([mid.x + dx, mid.y + dy, mid.z]);
            mask.push(false);
        }
    }
    let obstacle: Vec<Vector3<f64>> = pts[pts.len() - 9..]
        .iter()
        .map(|p| Vector3::from(*p))
        .collect();
    let arm = ArmModel::new(&common::sawyer().chain, &SAWYER_ARM).unwrap();
    let mut frames = Vec::new();
    common::sawyer()
        .chain
        .body_frames_into(&first, &mut frames)
        .unwrap();
    assert!(
        arm.hits(&frames, &obstacle),
        "the cluster is on the forearm"
    );

    // Without the check the same configuration is chosen, through the obstacle.
    assert_eq!(first, run(1.0, false, &pts, &mask).grasp);

    // With it the arm goes round: a different configuration, with every arm sphere clear.
    let checked = run(1.0, true, &pts, &mask).grasp;
    let moved = first
        .iter()
        .zip(&checked)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.1, "largest joint difference {moved} rad");
    common::sawyer()
        .chain
        .body_frames_into(&checked, &mut frames)
        .unwrap();
    assert!(
        !arm.hits(&frames, &obstacle),
        "{checked:?} still meets the points"
    );
}

#[test]
fn when_the_part_is_pulled_towards_the_forearm_expect_an_arm_configuration_it_never_meets() {
    let (pts, mask) = common::panel_with_handle();
    let unchecked = run(-1.0, false, &pts, &mask);
    assert!(
        unchecked.arm_met_points,
        "without the check the panel comes against the arm"
    );
    let checked = run(-1.0, true, &pts, &mask);
    assert!(
        !checked.arm_met_points,
        "grasped at {:?}, the arm still meets the panel",
        checked.grasp
    );
}

#[test]
fn when_the_part_would_meet_the_arm_only_near_its_goal_expect_the_default_to_tolerate_it() {
    let (pts, mask) = common::panel_with_handle();
    let unchecked = run(-1.0, false, &pts, &mask).grasp;
    let strict = run(-1.0, true, &pts, &mask).grasp;
    assert_ne!(unchecked, strict);
    // The panel meets the unchecked choice's forearm only in the last fifth of the pull.
    let default = ControllerConfig::default().arm_check_fraction;
    assert_eq!(run_with(-1.0, true, default, &pts, &mask).grasp, unchecked);
    assert_eq!(run_with(-1.0, true, 0.5, &pts, &mask).grasp, unchecked);
}

#[test]
fn when_the_chain_lacks_the_arm_bodies_expect_no_arm_model() {
    let mjcf = r#"<mujoco><worldbody><body name="b"><joint name="j" axis="0 0 1" range="-1 1"/>
        <site name="tip"/></body></worldbody></mujoco>"#;
    let doc = flowbot_controller::mjcf::parse_document(mjcf, "one.xml").unwrap();
    let m = flowbot_controller::mjcf::Mjcf::new(&doc, "one.xml").unwrap();
    let chain = flowbot_controller::kinematics::KinematicChain::from_mjcf(&m, "tip").unwrap();
    assert!(ArmModel::new(&chain, &SAWYER_ARM).is_none());
    assert!(ArmModel::new(&chain, &[]).is_some());
}
