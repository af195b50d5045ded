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

/// Placement search used to choose the default cabinet pose (prints; asserts nothing).
#[test]
#[ignore]
fn search_cabinet_placement() {
    use flowbot_twin::config::ObjectConfig;
    let mut cases = vec![];
    for plinth in [0.3, 0.45] {
        for (x, y, yaw) in [
            (1.1, -0.35, 0.0),
            (1.2, -0.45, 0.0),
            (1.0, -0.6, -0.5),
            (1.15, -0.6, -0.3),
            (1.0, -0.2, 0.3),
            (1.25, -0.2, 0.0),
            (1.1, -0.8, -0.7),
        ] {
            for left in [false, true] {
                cases.push((
                    plinth,
                    x,
                    if left { -y } else { y },
                    if left { -yaw } else { yaw },
                    left,
                ));
            }
        }
    }
    for (plinth, x, y, yaw, left) in cases {
        let mut scene = SceneConfig::default();
        scene.task.part = "door".into();
        if let ObjectConfig::Cabinet(c) = &mut scene.object {
            c.pose.position_m = [x, y, 0.0];
            c.pose.yaw_rad = yaw;
            c.door_hinge_positive_y = left;
            c.plinth_m = plinth;
        }
        let r = run_episode(
            &scene,
            &ControllerConfig::default(),
            &EpisodeConfig {
                keep_trace: false,
                ..Default::default()
            },
        );
        match r {
            Ok(r) => eprintln!(
                "PLACE plinth {plinth} x {x} y {y} yaw {yaw} left {left}: nd {:.3} fault {:?}",
                r.metrics.normalized_distance,
                r.metrics
                    .fault
                    .map(|f| f.chars().take(60).collect::<String>())
            ),
            Err(e) => {
                eprintln!("PLACE plinth {plinth} x {x} y {y} yaw {yaw} left {left}: error {e}")
            }
        }
    }
}
