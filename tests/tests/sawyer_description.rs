//! The Sawyer description: limits consistent with MuJoCo's compiled model, chosen acceleration
//! limits reachable within the effort limits, gravity compensation that holds the arm.

mod common;

use flowbot_controller::{CommandMode, JointCommand};

#[test]
fn when_model_is_compiled_expect_joint_ranges_and_effort_limits_match_description() {
    let twin = common::twin_with_part("door");
    let r = twin.robot().clone();
    for (i, name) in r.chain.joint_names().iter().enumerate() {
        let j = twin.joint_id(name).unwrap();
        let range = twin.model().jnt_range()[j];
        assert_eq!(
            range,
            [r.limits.position_min_rad[i], r.limits.position_max_rad[i]],
            "{name}"
        );
        let frc = twin.model().jnt_actfrcrange()[j];
        assert_eq!(
            frc,
            [-r.limits.effort_nm[i], r.limits.effort_nm[i]],
            "{name}"
        );
    }
}

#[test]
fn when_all_joints_accelerate_at_their_limits_expect_torque_within_effort_at_named_poses() {
    let mut twin = common::twin_with_part("door");
    let r = twin.robot().clone();
    let nv = twin.model().ffi().nv as usize;
    let dofs: Vec<usize> = r
        .chain
        .joint_names()
        .iter()
        .map(|n| twin.model().jnt_dofadr()[twin.joint_id(n).unwrap()] as usize)
        .collect();
    for pose in ["neutral", "ready", "zero"] {
        let q: [f64; 7] = r.pose(pose).unwrap().try_into().unwrap();
        twin.set_arm_qpos(&q).unwrap();
        let mut m = vec![0.0; nv * nv];
        twin.data().full_m(&mut m).unwrap();
        for (i, &di) in dofs.iter().enumerate() {
            // Worst case: every joint accelerates at its limit with the sign that adds up.
            let tau: f64 = dofs
                .iter()
                .enumerate()
                .map(|(k, &dk)| m[di * nv + dk].abs() * r.limits.acceleration_rad_s2[k])
                .sum();
            assert!(
                tau < r.limits.effort_nm[i],
                "{pose}: joint {i} needs {tau:.2} N·m for the acceleration limits, effort limit {}",
                r.limits.effort_nm[i]
            );
        }
    }
}

#[test]
fn when_torque_mode_commands_zero_expect_gravity_compensation_holds_the_arm() {
    let mut twin = common::twin_with_part("door");
    let q0 = twin.arm_qpos();
    let mut cmd = JointCommand::hold(q0, 0.02);
    cmd.mode = CommandMode::Torque;
    twin.set_command(&cmd).unwrap();
    twin.step_n(2000).unwrap();
    let q1 = twin.arm_qpos();
    let drift = q0
        .iter()
        .zip(q1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        drift < 1e-3,
        "arm drifted {drift} rad in 2 s with zero torque command"
    );
}

#[test]
fn when_position_mode_steps_a_joint_expect_it_tracks_the_target() {
    let mut twin = common::twin_with_part("door");
    let mut q = twin.arm_qpos();
    q[0] += 0.2;
    q[5] -= 0.2;
    twin.set_command(&JointCommand::hold(q, 0.02)).unwrap();
    twin.step_n(1500).unwrap();
    let got = twin.arm_qpos();
    for i in 0..7 {
        assert!(
            (got[i] - q[i]).abs() < 0.01,
            "joint {i}: target {} got {}",
            q[i],
            got[i]
        );
    }
}

#[test]
fn when_velocity_mode_commands_a_rate_expect_the_joint_moves_at_that_rate() {
    let mut twin = common::twin_with_part("door");
    let q = twin.arm_qpos();
    let mut cmd = JointCommand::hold(q, 0.02);
    cmd.mode = CommandMode::Velocity;
    cmd.velocity_rad_s[6] = 0.5;
    twin.set_command(&cmd).unwrap();
    twin.step_n(500).unwrap();
    let v = twin.joint_state().velocity_rad_s[6];
    assert!(
        (v - 0.5).abs() < 0.02,
        "right_j6 velocity {v}, commanded 0.5 rad/s"
    );
}
