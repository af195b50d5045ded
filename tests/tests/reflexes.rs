//! Each reflex fires on its injected fault, stops the episode, and carries the last 50 cycles.

use flowbot_controller::runtime::ControllerConfig;
use flowbot_twin::config::ObjectConfig;
use flowbot_twin::episode::{EpisodeConfig, EpisodeResult, run_episode};
use flowbot_twin::{FaultInjection, SceneConfig};

fn drawer_with(ep: EpisodeConfig, scene_edit: impl FnOnce(&mut SceneConfig)) -> EpisodeResult {
    drawer_with_controller(ep, scene_edit, &ControllerConfig::default())
}

fn drawer_with_controller(
    ep: EpisodeConfig,
    scene_edit: impl FnOnce(&mut SceneConfig),
    cfg: &ControllerConfig,
) -> EpisodeResult {
    let mut scene = SceneConfig::default();
    scene.task.part = "drawer".into();
    scene_edit(&mut scene);
    run_episode(
        &scene,
        cfg,
        &EpisodeConfig {
            keep_trace: false,
            ..ep
        },
    )
    .unwrap()
}

fn expect_reflex(r: &EpisodeResult, name: &str) {
    let f = r
        .fault
        .as_ref()
        .unwrap_or_else(|| panic!("no fault; metrics {:?}", r.metrics));
    assert_eq!(f.reflex.name(), name, "got {:?}: {}", f.reflex, f.detail);
    assert_eq!(
        f.history.len(),
        50,
        "fault report must carry the last 50 cycles"
    );
    assert!(
        f.history.windows(2).all(|w| w[1].time_s > w[0].time_s),
        "history out of order"
    );
    assert!(!r.metrics.success);
}

#[test]
fn when_perception_returns_nan_expect_perception_failed() {
    let mut ep = EpisodeConfig::default();
    ep.oracle_noise.inject_nan = true;
    expect_reflex(&drawer_with(ep, |_| {}), "perception_failed");
}

#[test]
fn when_observations_are_dropped_expect_perception_failed() {
    let ep = EpisodeConfig {
        faults: FaultInjection {
            drop_observations_after_s: Some(0.0),
            ..Default::default()
        },
        ..Default::default()
    };
    expect_reflex(&drawer_with(ep, |_| {}), "perception_failed");
}

#[test]
fn when_the_part_is_hidden_before_the_grasp_expect_perception_failed() {
    let ep = EpisodeConfig {
        faults: FaultInjection {
            hide_part_after_s: Some(0.0),
            ..Default::default()
        },
        ..Default::default()
    };
    expect_reflex(&drawer_with(ep, |_| {}), "perception_failed");
}

#[test]
fn when_the_part_is_hidden_after_the_first_estimate_expect_the_last_estimate_reused() {
    // The first articulation estimate is made at about 5.4 s (the arm starts turned away from the
    // camera); afterwards the camera sees nothing of the drawer: the replans keep its last
    // estimate and the drawer still opens.
    let ep = EpisodeConfig {
        faults: FaultInjection {
            hide_part_after_s: Some(6.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let r = drawer_with(ep, |_| {});
    assert!(r.fault.is_none(), "fault {:?}", r.fault.map(|f| f.detail));
    assert!(r.replans.len() >= 3, "{} replans", r.replans.len());
    let estimates: Vec<_> = r.replans.iter().filter_map(|p| p.estimate).collect();
    assert!(estimates.len() >= 2);
    assert!(
        estimates.windows(2).skip(1).all(|w| w[0].axis == w[1].axis),
        "replans after the part was hidden must reuse the last estimate"
    );
    assert!(
        r.metrics.success,
        "normalized distance {}",
        r.metrics.normalized_distance
    );
}

#[test]
fn when_the_grasp_slips_while_articulating_and_no_regrasp_is_allowed_expect_grasp_lost() {
    // The drawer's articulation starts at about 4.5 s.
    let ep = EpisodeConfig {
        faults: FaultInjection {
            gripper_slip_after_s: Some(6.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let cfg = ControllerConfig {
        max_regrasps: 0,
        ..Default::default()
    };
    let r = drawer_with_controller(ep, |_| {}, &cfg);
    expect_reflex(&r, "grasp_lost");
    assert!(r.fault.as_ref().unwrap().time_s >= 6.0);
    assert_eq!(r.metrics.regrasps, 0);
}

#[test]
fn when_the_grasp_slips_once_while_articulating_expect_a_regrasp_and_the_drawer_opened() {
    let ep = EpisodeConfig {
        faults: FaultInjection {
            gripper_slip_after_s: Some(6.0),
            gripper_slip_for_s: Some(0.3),
            ..Default::default()
        },
        ..Default::default()
    };
    let r = drawer_with(ep, |_| {});
    assert!(r.fault.is_none(), "fault {:?}", r.fault.map(|f| f.detail));
    assert_eq!(r.metrics.regrasps, 1);
    assert_eq!(r.metrics.limit_violations, 0);
    assert!(
        r.metrics.success,
        "normalized distance {}",
        r.metrics.normalized_distance
    );
    // One grasp plan per grasp.
    assert_eq!(r.replans.iter().filter(|p| p.grasp.is_some()).count(), 2);
}

#[test]
fn when_the_part_joint_is_locked_expect_the_arm_stops_with_bounded_force() {
    let ep = EpisodeConfig {
        faults: FaultInjection {
            lock_part_after_s: Some(0.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let r = drawer_with(ep, |_| {});
    let f = r
        .fault
        .as_ref()
        .expect("a locked joint must stop the episode");
    assert!(
        matches!(f.reflex.name(), "no_progress" | "force_too_high"),
        "got {:?}",
        f.reflex
    );
    assert_eq!(f.history.len(), 50);
    if f.reflex.name() == "no_progress" {
        // Every stall recovery was spent first (the lock never lets go).
        assert_eq!(
            r.metrics.stall_recoveries,
            ControllerConfig::default().max_stall_recoveries
        );
    }
    assert!(
        r.metrics.normalized_distance > 0.9,
        "a locked drawer moved: {}",
        r.metrics.normalized_distance
    );
    // Compliance: every commanded torque in the last cycles stayed within the effort limits.
    let limits = [80.0, 80.0, 40.0, 40.0, 9.0, 9.0, 9.0];
    for c in &f.history {
        for (t, l) in c.cmd_effort.iter().zip(limits) {
            assert!(t.abs() <= l, "torque {t} above {l}");
        }
    }
}

#[test]
fn when_the_part_joint_is_locked_for_a_while_expect_a_stall_recovery_and_the_drawer_opened() {
    // The drawer's articulation starts at about 4.5 s; the lock holds it from 5 s to 8 s.
    let locked_for_a_while = || EpisodeConfig {
        faults: FaultInjection {
            lock_part_after_s: Some(5.0),
            lock_part_for_s: Some(3.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let r = drawer_with(locked_for_a_while(), |_| {});
    assert!(r.fault.is_none(), "fault {:?}", r.fault.map(|f| f.detail));
    assert!(
        r.metrics.stall_recoveries >= 1,
        "{} stall recoveries",
        r.metrics.stall_recoveries
    );
    assert_eq!(r.metrics.limit_violations, 0);
    assert!(
        r.metrics.success,
        "normalized distance {}",
        r.metrics.normalized_distance
    );
    // Without stall recovery the same lock is a `no_progress` fault.
    let cfg = ControllerConfig {
        max_stall_recoveries: 0,
        ..Default::default()
    };
    let r = drawer_with_controller(locked_for_a_while(), |_| {}, &cfg);
    expect_reflex(&r, "no_progress");
    assert_eq!(r.metrics.stall_recoveries, 0);
}

#[test]
fn when_the_object_is_out_of_reach_expect_unreachable() {
    let r = drawer_with(EpisodeConfig::default(), |s| {
        if let ObjectConfig::Cabinet(c) = &mut s.object {
            c.pose.position_m = [2.4, -0.6, 0.0];
        }
    });
    expect_reflex(&r, "unreachable");
}
