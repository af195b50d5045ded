//! Closed-loop FlowBot++ episodes on the default cabinet with oracle perception.

use flowbot_controller::runtime::ControllerConfig;
use flowbot_twin::SceneConfig;
use flowbot_twin::episode::{EpisodeConfig, run_episode};

fn run(part: &str) -> flowbot_twin::episode::EpisodeResult {
    let mut scene = SceneConfig::default();
    scene.task.part = part.into();
    let r = run_episode(
        &scene,
        &ControllerConfig::default(),
        &EpisodeConfig::default(),
    )
    .unwrap();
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

#[test]
fn when_flowbot_pp_opens_the_door_with_oracle_perception_expect_success() {
    let r = run("door");
    assert!(
        r.metrics.success,
        "normalized distance {}",
        r.metrics.normalized_distance
    );
    assert_eq!(r.metrics.limit_violations, 0);
}

#[test]
fn when_flowbot_pp_opens_the_drawer_with_oracle_perception_expect_success() {
    let r = run("drawer");
    assert!(
        r.metrics.success,
        "normalized distance {}",
        r.metrics.normalized_distance
    );
    assert_eq!(r.metrics.limit_violations, 0);
}
