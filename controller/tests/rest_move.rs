//! The held reference's rest-to-rest move (`runtime::RestMove`, the yield after a stall and the
//! unload before the release): sampled at the control rate, it starts and ends at rest, its
//! commanded velocity is the derivative of its positions, and its velocity, acceleration and
//! jerk stay within the given share of the Sawyer's limits.

mod common;

use flowbot_controller::runtime::RestMove;

const DT_S: f64 = 1e-3;

/// Positions and velocities sampled every millisecond from 5 ms before the start to 5 ms
/// after the end.
fn samples(m: &RestMove<7>, start_s: f64) -> Vec<([f64; 7], [f64; 7])> {
    let ticks = (m.duration_s() / DT_S).ceil() as i64 + 10;
    (-5..ticks)
        .map(|k| m.sample(start_s + k as f64 * DT_S))
        .collect()
}

#[test]
fn when_a_move_is_sampled_at_the_control_rate_expect_it_within_the_share_of_every_limit() {
    let robot = common::sawyer();
    let lim = &robot.limits;
    let from = [0.0, -0.5, 0.2, 1.0, -0.3, 0.6, 0.1];
    let to = [0.3, -0.45, 0.1, 1.02, -0.3, 0.9, -0.2];
    let share = 0.5;
    let m = RestMove::new(from, to, 2.0, lim, share, 0.1);
    let s = samples(&m, 2.0);
    let mut peak = [0.0f64; 3]; // largest share of the velocity, acceleration, jerk limits
    let mut mismatch: f64 = 0.0;
    for w in s.windows(4) {
        for i in 0..7 {
            let v = w[3].1[i];
            let a = (w[3].1[i] - w[2].1[i]) / DT_S;
            let a_prev = (w[2].1[i] - w[1].1[i]) / DT_S;
            let j = (a - a_prev) / DT_S;
            peak[0] = peak[0].max(v.abs() / lim.velocity_rad_s[i]);
            peak[1] = peak[1].max(a.abs() / lim.acceleration_rad_s2[i]);
            peak[2] = peak[2].max(j.abs() / lim.jerk_rad_s3[i]);
            let dq = (w[3].0[i] - w[2].0[i]) / DT_S;
            mismatch = mismatch.max((dq - 0.5 * (w[3].1[i] + w[2].1[i])).abs());
        }
    }
    for (what, p) in ["velocity", "acceleration", "jerk"].iter().zip(peak) {
        assert!(p <= share + 1e-3, "{what} at {p} of its limit");
    }
    // The duration is the shortest the limits allow: one of them is nearly used up.
    assert!(
        peak.iter().cloned().fold(0.0, f64::max) > 0.9 * share,
        "peaks {peak:?} of the limits: the move is slower than it needs to be"
    );
    assert!(
        mismatch < 1e-4,
        "velocity {mismatch} rad/s off the positions"
    );
    // At rest before the start and after the end, exactly at both ends.
    let (first, last) = (s[0], s[s.len() - 1]);
    assert_eq!(first, (from, [0.0; 7]));
    assert_eq!(last, (to, [0.0; 7]));
    assert_eq!(m.sample(2.0), (from, [0.0; 7]));
    assert!(m.finished(2.0 + m.duration_s()));
    assert!(!m.finished(2.0 + 0.99 * m.duration_s()));
}

#[test]
fn when_the_gap_is_tiny_expect_the_minimum_duration() {
    let robot = common::sawyer();
    let from = [0.0; 7];
    let mut to = [0.0; 7];
    to[3] = 1e-5;
    let m = RestMove::new(from, to, 0.0, &robot.limits, 0.5, 0.3);
    assert_eq!(m.duration_s(), 0.3);
    let m = RestMove::new(from, from, 0.0, &robot.limits, 0.5, 0.0);
    assert_eq!(m.duration_s(), 0.0);
    // A move of no duration is at its end at once.
    assert_eq!(m.sample(-1.0), (from, [0.0; 7]));
}

#[test]
fn when_a_joint_moves_twice_as_far_expect_a_longer_move_bounded_by_the_same_limits() {
    let robot = common::sawyer();
    let from = [0.0; 7];
    let near: [f64; 7] = std::array::from_fn(|i| if i == 0 { 0.2 } else { 0.0 });
    let far: [f64; 7] = std::array::from_fn(|i| if i == 0 { 0.4 } else { 0.0 });
    let a = RestMove::new(from, near, 0.0, &robot.limits, 0.5, 0.0);
    let b = RestMove::new(from, far, 0.0, &robot.limits, 0.5, 0.0);
    assert!(b.duration_s() > a.duration_s());
    // Twice the distance takes between 2^(1/3) and 2 times as long (jerk- to velocity-bound).
    let ratio = b.duration_s() / a.duration_s();
    assert!(
        (2f64.cbrt() - 1e-9..=2.0 + 1e-9).contains(&ratio),
        "ratio {ratio}"
    );
}
