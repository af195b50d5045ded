//! Placement search used to choose the default cabinet pose: runs the door episode for a grid of
//! plinth heights, positions, yaws and hinge sides and prints the normalized distance of each.
//!
//! `cargo run --release -p flowbot-tools --example placement_search`

use flowbot_controller::runtime::ControllerConfig;
use flowbot_twin::SceneConfig;
use flowbot_twin::config::ObjectConfig;
use flowbot_twin::episode::{EpisodeConfig, run_episode};

fn main() -> anyhow::Result<()> {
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
                let (y, yaw) = if left { (-y, -yaw) } else { (y, yaw) };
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
                )?;
                println!(
                    "plinth {plinth} x {x} y {y} yaw {yaw} hinge_positive_y {left}: normalized distance {:.3} {}",
                    r.metrics.normalized_distance,
                    r.metrics.fault.unwrap_or_default()
                );
            }
        }
    }
    Ok(())
}
