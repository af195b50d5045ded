//! Command validation: each check fires on its own violation, in the documented order.

use flowbot_controller::RobotDescription;
use flowbot_controller::plant::{CommandMode, JointCommand};
use flowbot_controller::runtime::{CommandValidator, Reflex};

fn setup() -> (CommandValidator, JointCommand<7>) {
    let r =
        RobotDescription::from_mjcf(flowbot_robots::sawyer::MJCF, "sawyer.xml", "sawyer").unwrap();
    let q: [f64; 7] = r.pose("neutral").unwrap().try_into().unwrap();
    let mut v = CommandValidator::new(&r.limits, 1e-3);
    v.reset(&q);
    let cmd = JointCommand::hold(q, 0.01);
    v.validate(0.0, &cmd).unwrap();
    (v, cmd)
}

#[test]
fn when_a_command_comes_too_soon_expect_rate_limit() {
    let (mut v, cmd) = setup();
    assert!(matches!(
        v.validate(0.0001, &cmd),
        Err(Reflex::RateLimit { .. })
    ));
}

#[test]
fn when_a_field_is_nan_expect_not_finite_before_any_limit_check() {
    let (mut v, mut cmd) = setup();
    cmd.position_rad[2] = f64::NAN;
    cmd.velocity_rad_s[0] = 100.0; // would also violate the velocity limit: NaN is checked first
    assert_eq!(
        v.validate(0.001, &cmd),
        Err(Reflex::NotFinite { field: 0, joint: 2 })
    );
}

#[test]
fn when_position_leaves_the_range_expect_position_limit() {
    let (mut v, mut cmd) = setup();
    cmd.position_rad[1] = 2.5;
    assert!(matches!(
        v.validate(0.001, &cmd),
        Err(Reflex::PositionLimit { joint: 1, .. })
    ));
}

#[test]
fn when_velocity_exceeds_the_limit_expect_velocity_limit() {
    let (mut v, mut cmd) = setup();
    cmd.velocity_rad_s[4] = 4.0;
    assert!(matches!(
        v.validate(0.001, &cmd),
        Err(Reflex::VelocityLimit { joint: 4, .. })
    ));
}

#[test]
fn when_velocity_jumps_expect_acceleration_limit() {
    let (mut v, mut cmd) = setup();
    cmd.velocity_rad_s[0] = 0.1; // 100 rad/s² in one millisecond
    assert!(matches!(
        v.validate(0.001, &cmd),
        Err(Reflex::AccelerationLimit { joint: 0, .. })
    ));
}

#[test]
fn when_acceleration_jumps_expect_jerk_limit() {
    let (mut v, mut cmd) = setup();
    cmd.velocity_rad_s[6] = 0.0085; // 8.5 rad/s² at once: within acceleration (9), jerk 8500 rad/s³
    cmd.position_rad[6] += 0.0000085;
    assert!(matches!(
        v.validate(0.001, &cmd),
        Err(Reflex::JerkLimit { joint: 6, .. })
    ));
}

#[test]
fn when_position_jumps_expect_discontinuity() {
    let (mut v, mut cmd) = setup();
    cmd.position_rad[3] += 0.05;
    assert!(matches!(
        v.validate(0.001, &cmd),
        Err(Reflex::Discontinuity { joint: 3, .. })
    ));
}

#[test]
fn when_torque_exceeds_the_effort_limit_expect_torque_too_high() {
    let (mut v, mut cmd) = setup();
    cmd.mode = CommandMode::Torque;
    cmd.effort_nm[5] = 12.0;
    assert!(matches!(
        v.validate(0.001, &cmd),
        Err(Reflex::TorqueTooHigh { joint: 5, .. })
    ));
}

#[test]
fn when_commands_are_smooth_expect_acceptance() {
    let (mut v, cmd) = setup();
    for k in 1..100 {
        v.validate(k as f64 * 1e-3, &cmd).unwrap();
    }
}
