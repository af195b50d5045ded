//! A smooth stop that the end of its track cuts short: the release is asked for late in the
//! first articulation segment, so the slowed playback reaches the track's last sample between
//! two ticks. The reference must then come to rest on that sample (where the segment would have
//! ended without the stop), its velocity never dropped a tick early, and every command stays
//! within the jerk limits as the validator measures them (finite differences of the commanded
//! velocities).

mod common;

use flowbot_controller::motion::PathLimits;
use flowbot_controller::runtime::{ControllerConfig, Phase, TickStatus};

/// What one episode commanded.
struct Outcome {
    status: TickStatus,
    /// Largest |jerk| / limit over the joints and ticks, by backward differences of the
    /// commanded velocities, as the validator computes it.
    worst_jerk_ratio: f64,
    /// Ticks spent in the first articulation segment.
    first_segment_ticks: usize,
    /// Commanded position and velocity on the first tick after the first segment
    /// [rad, rad/s].
    after_segment: Option<([f64; 7], [f64; 7])>,
}

/// A drawer pulled along −x with `cfg`, the arm tracking perfectly. With `release_at_tick`, the release is
/// asked for that many ticks into the first articulation segment (as the twin does when the
/// part reaches the goal); without, the run stops after the first segment.
fn run(cfg: ControllerConfig, release_at_tick: Option<usize>) -> Outcome {
    let jerk_limit_rad_s3 = common::sawyer().limits.jerk_rad_s3;
    let (mut ctrl, mut state) = common::started(cfg);
    let (pts, mask) = common::panel_with_handle();
    let mut perception = common::UniformSlide([-1.0, 0.0, 0.0]);
    let mut phases = Vec::new();
    let mut last_qd: Option<[f64; 7]> = None;
    let mut last_qdd = [0.0; 7];
    let mut worst_jerk_ratio: f64 = 0.0;
    let mut first_segment_ticks = 0;
    let mut after_segment = None;
    let mut status = TickStatus::Running;
    for _ in 0..300_000 {
        let (cmd, s, phase) = common::tick_recording(&mut ctrl, &state, &mut phases);
        status = s;
        if let Some(prev) = last_qd {
            for i in 0..7 {
                let qdd = (cmd.velocity_rad_s[i] - prev[i]) / 1e-3;
                let jerk = (qdd - last_qdd[i]) / 1e-3;
                worst_jerk_ratio = worst_jerk_ratio.max(jerk.abs() / jerk_limit_rad_s3[i]);
                last_qdd[i] = qdd;
            }
        }
        last_qd = Some(cmd.velocity_rad_s);
        if after_segment.is_none() {
            if phase == Phase::Articulate {
                first_segment_ticks += 1;
                if release_at_tick == Some(first_segment_ticks) {
                    ctrl.request_release();
                }
            } else if first_segment_ticks > 0 {
                after_segment = Some((cmd.position_rad, cmd.velocity_rad_s));
                if release_at_tick.is_none() {
                    break;
                }
            }
        }
        match status {
            TickStatus::Fault(_) | TickStatus::Done => break,
            TickStatus::NeedsService => {
                common::serve(&mut ctrl, &state, &mut perception, &pts, &mask)
            }
            TickStatus::Running => {}
        }
        common::track_perfectly(&mut state, &cmd);
    }
    Outcome {
        status,
        worst_jerk_ratio,
        first_segment_ticks,
        after_segment,
    }
}

#[test]
fn when_the_track_ends_during_a_smooth_stop_expect_rest_on_its_last_sample_within_the_jerk_limits()
{
    let full = run(ControllerConfig::default(), None);
    let n = full.first_segment_ticks;
    assert!(n > 1000, "the first segment lasts {n} ticks");
    let (end_q, end_qd) = full.after_segment.expect("the first segment ends");
    assert_eq!(end_qd, [0.0; 7], "the segment ends at rest");
    // A stop of T seconds covers T/2 of the track's time, and T is at least 0.8 s: a release
    // asked for less than 0.4 s before the segment's end is cut short by it, at every fractional
    // track position the slowed playback passes.
    for back in (15..400).step_by(7) {
        let o = run(ControllerConfig::default(), Some(n - back));
        let at = format!("release {back} ticks before the segment's end");
        assert!(
            !matches!(o.status, TickStatus::Fault(_)),
            "{at}: {:?}",
            o.status
        );
        let (q, qd) = o.after_segment.expect("the first segment ends");
        assert_eq!(qd, [0.0; 7], "{at}: not at rest");
        assert_eq!(
            q,
            end_q,
            "{at}: stopped {:.3e} rad from the track's last sample",
            common::max_joint_gap(&q, &end_q)
        );
        assert!(
            o.first_segment_ticks > n,
            "{at}: the stop did not slow the segment"
        );
        assert!(
            o.worst_jerk_ratio <= 1.0,
            "{at}: jerk {:.3} of the limit",
            o.worst_jerk_ratio
        );
    }
}

#[test]
fn when_a_fast_segment_stops_expect_a_stop_longer_than_the_shortest_within_the_jerk_limits() {
    // A pull six times the default path speed, stopped a quarter into its segment: the joints
    // move fast enough that a stop of the shortest length (0.8 s) would add more jerk or
    // acceleration than the 10 % of a joint's limits that the track (planned within 90 %)
    // leaves. (On this segment the track's own jerk is low there, so even the shortest stop
    // would have stayed within the limits; the stop's length does not count on that.)
    let cfg = ControllerConfig {
        path: PathLimits {
            speed_m_s: 0.5,
            acceleration_m_s2: 1.5,
            jerk_m_s3: 15.0,
            ..PathLimits::default()
        },
        horizon_steps: 10,
        prismatic_step_m: 0.04,
        ..ControllerConfig::default()
    };
    let full = run(cfg.clone(), None);
    let n = full.first_segment_ticks;
    let o = run(cfg, Some(n / 4));
    assert!(!matches!(o.status, TickStatus::Fault(_)), "{:?}", o.status);
    let stop_ticks = o.first_segment_ticks - n / 4;
    assert!(
        o.worst_jerk_ratio <= 1.0,
        "jerk {:.3} of the limit",
        o.worst_jerk_ratio
    );
    assert!(stop_ticks > 800, "the stop lasted {stop_ticks} ticks");
}
