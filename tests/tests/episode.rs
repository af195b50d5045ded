//! Closed-loop FlowBot++ episodes on the default cabinet with oracle perception.

use flowbot_controller::runtime::ControllerConfig;
use flowbot_twin::SceneConfig;
use flowbot_twin::episode::{EpisodeConfig, run_episode};

fn run(part: &str) -> flowbot_twin::episode::EpisodeResult {
    run_with(part, &ControllerConfig::default())
}

fn run_with(part: &str, cfg: &ControllerConfig) -> flowbot_twin::episode::EpisodeResult {
    let mut scene = SceneConfig::default();
    scene.task.part = part.into();
    let r = run_episode(&scene, cfg, &EpisodeConfig::default()).unwrap();
    eprintln!("{part}: {}", serde_json::to_string(&r.metrics).unwrap());
    if let Some(f) = &r.fault {
        eprintln!("fault: {:?} in {:?}: {}", f.reflex, f.phase, f.detail);
    }
    if let Some(g) = r.replans.first().and_then(|p| p.grasp) {
        eprintln!(
            "  grasp at {:?} approach {:?} jaw {:?} {:?}",
            g.grasp_point, g.approach, g.jaw, g.feature
        );
    }
    for p in &r.replans {
        eprintln!(
            "  replan t={:.2} {:?} est {:?} steps {} seg {:.2}s",
            p.time_s,
            p.phase,
            p.estimate.map(|e| (e.axis, e.origin)),
            p.steps_done,
            p.segment_s
        );
    }
    r
}

/// The episode opened its part, with no limit violation.
fn assert_opened(r: &flowbot_twin::episode::EpisodeResult) {
    assert!(
        r.metrics.success,
        "normalized distance {}",
        r.metrics.normalized_distance
    );
    assert_eq!(r.metrics.limit_violations, 0);
}

#[test]
fn when_flowbot_pp_opens_the_door_with_oracle_perception_expect_success() {
    let r = run("door");
    assert_opened(&r);
}

#[test]
fn when_flowbot_pp_opens_the_drawer_with_oracle_perception_expect_success() {
    let r = run("drawer");
    assert_opened(&r);
}

#[test]
fn when_segments_are_planned_from_the_reference_pose_expect_success_too() {
    // The default plans each segment from the measured pose (the two tests above, where a jump
    // at a segment's start would trip the discontinuity reflex); the reference-pose option, the
    // earlier behaviour, still opens both parts.
    let cfg = ControllerConfig {
        replan_from_measured_pose: false,
        ..Default::default()
    };
    for part in ["door", "drawer"] {
        let r = run_with(part, &cfg);
        assert!(r.fault.is_none(), "{part}: {:?}", r.fault.map(|f| f.reflex));
        assert!(
            r.metrics.success,
            "{part}: normalized distance {}",
            r.metrics.normalized_distance
        );
        assert_eq!(r.metrics.limit_violations, 0, "{part}");
        assert!(r.replans.len() >= 3, "{part}: {} replans", r.replans.len());
    }
}

#[test]
fn when_the_best_grasps_approach_cannot_be_time_scaled_expect_the_next_grasp_and_success() {
    // trash_can-0003: the grasp scored best first has an approach line whose IK changes branch
    // (joint 3's jerk 354 > 40 rad/s³ at the slowest time scaling). Before the planner checked
    // each candidate's approach, the episode ended there with `unreachable`; now the next
    // candidate is taken.
    let scene = SceneConfig::for_instance("trash_can-0003").unwrap();
    let r = run_episode(
        &scene,
        &ControllerConfig::default(),
        &EpisodeConfig::default(),
    )
    .unwrap();
    assert!(r.fault.is_none(), "{:?}", r.fault.map(|f| f.detail));
    assert_opened(&r);
}

#[test]
fn when_a_new_grasps_free_motion_would_cross_the_lid_expect_the_detour_and_the_lid_open() {
    // toilet-0009: the lid meets the edge of reach short of its stop, and the arm grasps it anew
    // (`regrasp_at_reach_end`). From the back-off pose beside the raised lid, the direct joint
    // motion to the new pre-grasp swept the gripper through the lid and knocked it back down.
    let scene = SceneConfig::for_instance("toilet-0009").unwrap();
    let ep = EpisodeConfig::default();
    let checked = run_episode(&scene, &ControllerConfig::default(), &ep).unwrap();
    // The stop of an approach that pushes the part to the goal (`stop_approach_at_goal`) also
    // saves the direct motion here (0.060 instead of 0.282): it is off on both sides of the
    // comparison below, which is about the free-motion check alone.
    let unchecked = ControllerConfig {
        check_free_motion: false,
        stop_approach_at_goal: false,
        ..Default::default()
    };
    let checked_alone = ControllerConfig {
        stop_approach_at_goal: false,
        ..Default::default()
    };
    let checked_alone = run_episode(&scene, &checked_alone, &ep).unwrap();
    assert_opened(&checked_alone);
    let direct = run_episode(&scene, &unchecked, &ep).unwrap();
    eprintln!(
        "checked: nd {:.4}, {} regrasps; direct: nd {:.4}, {} regrasps",
        checked.metrics.normalized_distance,
        checked.metrics.regrasps,
        direct.metrics.normalized_distance,
        direct.metrics.regrasps
    );
    assert!(checked.metrics.regrasps >= 1, "no new grasp was made");
    assert_opened(&checked);
    assert!(
        direct.metrics.normalized_distance > checked_alone.metrics.normalized_distance + 0.1,
        "without the check the lid ends at {:.4}, with it at {:.4}",
        direct.metrics.normalized_distance,
        checked_alone.metrics.normalized_distance
    );
}
