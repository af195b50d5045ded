//! An episode run twice gives a bit-identical per-tick trace.

use flowbot_controller::runtime::ControllerConfig;
use flowbot_twin::SceneConfig;
use flowbot_twin::episode::{EpisodeConfig, run_episode};

#[test]
fn when_an_episode_is_run_twice_expect_a_bit_identical_trace() {
    let mut scene = SceneConfig::default();
    scene.task.part = "drawer".into();
    let run = || {
        let r = run_episode(
            &scene,
            &ControllerConfig::default(),
            &EpisodeConfig::default(),
        )
        .unwrap();
        r.trace
            .iter()
            .flat_map(|t| {
                t.q.iter()
                    .chain(t.cmd_q.iter())
                    .chain(t.cmd_effort.iter())
                    .chain([t.part_q, t.time_s, t.gripper_m].iter())
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<u64>>()
    };
    let a = run();
    let b = run();
    assert!(a.len() > 10_000, "trace too short: {}", a.len());
    assert_eq!(a, b, "traces differ");
}
