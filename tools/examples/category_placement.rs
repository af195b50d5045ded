//! Placement search for one benchmark category: runs FlowBot++ with oracle perception on the first
//! N instances for a grid of handle positions (distance from the robot along the default line,
//! sideways offset, height) and yaws, and prints the success count of each placement.
//!
//! `cargo run --release -p flowbot-tools --example category_placement -- box 6 [wide | yaw=1.1,1.6 | at=0.8,-0.4,0.95,-0.6]`

use flowbot_controller::runtime::ControllerConfig;
use flowbot_objects::benchmark::{Category, Placement, category_placement};
use flowbot_objects::families::Motion;
use flowbot_twin::SceneConfig;
use flowbot_twin::config::ObjectConfig;
use flowbot_twin::episode::{EpisodeConfig, run_episode};
use rayon::prelude::*;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let cat = Category::from_name(args.get(1).map(String::as_str).unwrap_or("box"))
        .ok_or_else(|| anyhow::anyhow!("unknown category"))?;
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let ids: Vec<String> = (0..n).map(|i| format!("{}-{i:04}", cat.name())).collect();
    let motion = flowbot_objects::benchmark::instance(&ids[0])?.entry.motion;
    let (base, yaw0) = category_placement(cat, motion);
    let dirs = [
        (-0.12, 0.0),
        (-0.06, 0.0),
        (0.0, 0.0),
        (0.06, 0.0),
        (0.0, -0.08),
        (0.0, 0.08),
    ];
    let dzs = if motion == Motion::VerticalDoor || motion == Motion::Drawer {
        vec![0.0, -0.1]
    } else {
        vec![-0.1, 0.0, 0.1]
    };
    // A third argument `wide` scans yaws ±1.2 rad around the default instead of ±0.3; a list
    // such as `yaw=1.1,1.6` scans those absolute yaws [rad].
    let yaw_list = args.get(3).and_then(|a| a.strip_prefix("yaw=")).map(|l| {
        l.split(',')
            .filter_map(|v| v.parse::<f64>().ok())
            .collect::<Vec<_>>()
    });
    let yaws: Vec<f64> = if let Some(list) = yaw_list {
        list
    } else if args.get(3).map(String::as_str) == Some("wide") {
        [-1.2, -0.6, 0.0, 0.6, 1.2]
            .iter()
            .map(|d| yaw0 + d)
            .collect()
    } else {
        vec![yaw0 - 0.3, yaw0, yaw0 + 0.3]
    };
    // `at=x,y,z,yaw` evaluates that one placement (handle point [m], yaw [rad]) instead of the
    // grid around the default.
    let at: Option<Vec<f64>> = args
        .get(3)
        .and_then(|a| a.strip_prefix("at="))
        .map(|l| l.split(',').filter_map(|v| v.parse::<f64>().ok()).collect());
    let mut grid = Vec::new();
    if let Some(at) = &at {
        anyhow::ensure!(at.len() == 4, "at= needs x,y,z,yaw");
        let r = (base[0] * base[0] + base[1] * base[1]).sqrt();
        let (ux, uy) = (base[0] / r, base[1] / r);
        // Express the point in the (along, across) offsets the grid uses.
        let (dx, dy, dz) = (at[0] - base[0], at[1] - base[1], at[2] - base[2]);
        grid.push((dx * ux + dy * uy, -dx * uy + dy * ux, dz, at[3]));
    }
    for (dr, ds) in dirs.iter().copied().filter(|_| at.is_none()) {
        for dz in &dzs {
            for yaw in &yaws {
                grid.push((dr, ds, *dz, *yaw));
            }
        }
    }
    let results: Vec<String> = grid
        .par_iter()
        .map(|(dr, ds, dz, yaw)| {
            // Along the line from the robot to the default point (dr) and across it (ds).
            let r = (base[0] * base[0] + base[1] * base[1]).sqrt();
            let (ux, uy) = (base[0] / r, base[1] / r);
            let handle = [
                base[0] + dr * ux - ds * uy,
                base[1] + dr * uy + ds * ux,
                base[2] + dz,
            ];
            let mut ok = 0;
            let mut nd = 0.0;
            let mut faults = Vec::new();
            for id in &ids {
                let mut scene = SceneConfig::for_instance(id).expect("id");
                if let ObjectConfig::Benchmark(b) = &mut scene.object {
                    b.placement = Some(Placement {
                        handle_m: handle,
                        yaw_rad: *yaw,
                    });
                }
                match run_episode(
                    &scene,
                    &ControllerConfig::default(),
                    &EpisodeConfig {
                        keep_trace: false,
                        ..Default::default()
                    },
                ) {
                    Ok(r) => {
                        ok += r.metrics.success as usize;
                        nd += r.metrics.normalized_distance;
                        if let Some(f) = r.metrics.fault {
                            faults.push(f.split(':').next().unwrap_or("").to_string());
                        }
                    }
                    Err(e) => faults.push(format!("error {e}")),
                }
            }
            format!(
                "handle [{:.2}, {:.2}, {:.2}] yaw {:.2}: {ok}/{} nd {:.3} {:?}",
                handle[0],
                handle[1],
                handle[2],
                yaw,
                ids.len(),
                nd / ids.len() as f64,
                faults
            )
        })
        .collect();
    for r in results {
        println!("{r}");
    }
    Ok(())
}
