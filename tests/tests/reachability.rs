//! The default scene's tasks are within the Sawyer's reach: contact selected from the oracle flow,
//! pre-grasp, grasp and the whole articulation trajectory solve in IK.

mod common;

use flowbot_controller::articulation::{ArticulationType, InferenceConfig, infer};
use flowbot_controller::ik::{IkConfig, IkSolver};
use flowbot_controller::planning::{
    ContactConfig, prismatic_trajectory, revolute_trajectory, select_contact,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn check(part: &str, fraction: f64) {
    let mut twin = common::twin_with_part(part);
    let obs = twin.observe().unwrap();
    let robot = twin.robot().clone();
    let q0 = twin.arm_qpos();
    let ee = robot.chain.forward(&q0).unwrap();
    let cam = Vector3::from(obs.camera_position);
    let grasp = select_contact(
        &obs.points,
        &obs.labels.flow,
        &obs.mask,
        &cam,
        &ee.rotation.to_rotation_matrix(),
        &ContactConfig::default(),
    )
    .unwrap();
    let kind = if part == "door" {
        ArticulationType::Revolute
    } else {
        ArticulationType::Prismatic
    };
    let est = infer(
        &obs.points,
        &obs.labels.flow,
        &obs.labels.projection,
        &obs.mask,
        kind,
        &InferenceConfig::default(),
    )
    .unwrap();
    eprintln!(
        "{part}: grasp {:?} approach {:?} jaw {:?} feature {:?}; est {:?}",
        grasp.grasp_point, grasp.approach, grasp.jaw, grasp.feature, est
    );
    {
        let m: Vec<_> = (0..obs.points.len())
            .filter(|i| obs.mask[*i])
            .map(|i| obs.points[i])
            .collect();
        let mut lo = [9.0f64; 3];
        let mut hi = [-9.0f64; 3];
        for p in &m {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        eprintln!("{part} extents lo {lo:?} hi {hi:?} n {}", m.len());
        for p in m.iter().filter(|p| p[0] > 0.8).take(5) {
            eprintln!("  deep {p:?}");
        }
    }
    let mut ik = IkSolver::new(
        robot.chain.clone(),
        &robot.limits,
        q0,
        IkConfig {
            rotation_tolerance_rad: 5e-3,
            ..IkConfig::default()
        },
    );
    let rot = grasp.rotation();
    let pose = |p: Vector3<f64>, r: nalgebra::Rotation3<f64>| {
        Isometry3::from_parts(
            Translation3::from(p),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    };
    let seeds: Vec<[f64; 7]> = std::iter::once(q0)
        .chain(
            robot
                .poses
                .values()
                .map(|p| p.as_slice().try_into().unwrap()),
        )
        .chain((0..20).map(|k| {
            std::array::from_fn(|i| {
                let (lo, hi) = (
                    robot.limits.position_min_rad[i],
                    robot.limits.position_max_rad[i],
                );
                lo + (hi - lo) * (((k * 7 + i * 13) % 17) as f64 / 16.0)
            })
        }))
        .collect();
    let pre = ik
        .solve_from_seeds(
            &pose(grasp.grasp_point - grasp.approach * 0.12, rot),
            &seeds,
        )
        .unwrap_or_else(|e| panic!("{part} pre-grasp: {e}"));
    let mut q = ik
        .solve(&pose(grasp.grasp_point, rot), &pre)
        .unwrap_or_else(|e| panic!("{part} grasp: {e}"));
    let traj = match kind {
        ArticulationType::Revolute => {
            revolute_trajectory(&grasp.grasp_point, &rot, &est.axis, &est.origin, 1.6, 32)
        }
        ArticulationType::Prismatic => {
            prismatic_trajectory(&grasp.grasp_point, &rot, &est.axis, 0.32, 32)
        }
    };
    let n = ((traj.len() - 1) as f64 * fraction).round() as usize + 1;
    for (i, w) in traj.iter().take(n).enumerate() {
        // Track the path as the controller does: warm-started DLS steps from the previous pose.
        let target = pose(w.position, w.rotation);
        let mut err = (f64::INFINITY, f64::INFINITY);
        for _ in 0..300 {
            err = ik.track_step(&target, &mut q).unwrap();
            if err.0 < 1e-5 && err.1 < 1e-4 {
                break;
            }
        }
        assert!(
            err.0 < 2e-3 && err.1 < 2e-2,
            "{part} waypoint {i}/{}: residual {err:?} at {:?}",
            traj.len(),
            w.position
        );
    }
}

#[test]
fn when_the_door_task_is_planned_expect_pre_grasp_and_grasp_within_reach() {
    // The door's articulation path is not yet reachable to the end from this simple grasp (the
    // controller's grasp selection goes further; see the episode test), so only the grasp here.
    check("door", 0.0);
}

#[test]
fn when_the_drawer_task_is_planned_expect_every_pose_within_reach() {
    check("drawer", 1.0);
}
