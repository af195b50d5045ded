//! `flowbot bench`: timing figures, printed (never asserted).

use std::time::Instant;

use anyhow::Result;
use clap::Args;
use flowbot_controller::JointCommand;
use flowbot_tools::outln;
use flowbot_twin::Twin;
use flowbot_twin::camera::CameraRays;
use flowbot_twin::labels::compute_labels;

use crate::SceneArgs;

/// Measure physics step time, observation time (ray-cast render + back-projection + sampling) for
/// the configured camera, and label time.
#[derive(Debug, Args)]
pub struct BenchCmd {
    #[command(flatten)]
    scene: SceneArgs,
    /// Physics steps to time.
    #[arg(long, default_value_t = 5000)]
    steps: usize,
    /// Observations to time.
    #[arg(long, default_value_t = 20)]
    observations: usize,
}

fn stats(name: &str, unit_scale: f64, unit: &str, mut v: Vec<f64>) -> Result<()> {
    v.sort_by(|a, b| a.total_cmp(b));
    let pct = |p: f64| v[((v.len() as f64 - 1.0) * p).round() as usize];
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    outln!(
        "{name:<28} n={:<6} mean {:>9.3} {unit}  p50 {:>9.3} {unit}  p99 {:>9.3} {unit}  max {:>9.3} {unit}",
        v.len(),
        mean * unit_scale,
        pct(0.5) * unit_scale,
        pct(0.99) * unit_scale,
        v[v.len() - 1] * unit_scale
    )?;
    Ok(())
}

impl BenchCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        anyhow::ensure!(
            (1..=1_000_000).contains(&self.steps) && (1..=10_000).contains(&self.observations),
            "--steps {} / --observations {}: must be within 1 … 1,000,000 and 1 … 10,000",
            self.steps,
            self.observations
        );
        let cfg = super::load_config(&self.scene)?;
        let mut twin = Twin::new(&cfg)?;
        outln!(
            "scene: default Sawyer + {:?} part '{}'; timestep {} s; camera {}x{}",
            twin.object().name,
            cfg.task.part,
            twin.timestep_s(),
            cfg.camera.width_px,
            cfg.camera.height_px
        )?;
        // Physics: hold the neutral pose in position mode, gripper open.
        let q = twin.arm_qpos();
        twin.set_command(&JointCommand::hold(q, 0.02))?;
        let mut step_times = Vec::with_capacity(self.steps);
        for _ in 0..self.steps {
            let t = Instant::now();
            twin.step()?;
            step_times.push(t.elapsed().as_secs_f64());
        }
        stats("physics step", 1e6, "us", step_times.clone())?;
        let total: f64 = step_times.iter().sum();
        outln!(
            "{:<28} {:.1}x real time",
            "physics speed",
            self.steps as f64 * twin.timestep_s() / total
        )?;

        let rays = CameraRays::new(&cfg.camera);
        let (mut render, mut back, mut sample, mut label, mut total) =
            (vec![], vec![], vec![], vec![], vec![]);
        let mut last = None;
        for _ in 0..self.observations {
            twin.step_n(10)?;
            let t = Instant::now();
            let obs = twin.observe_with(&rays)?;
            total.push(t.elapsed().as_secs_f64());
            render.push(obs.timings.raycast_s);
            back.push(obs.timings.backproject_s);
            sample.push(obs.timings.sample_s);
            label.push(obs.timings.label_s);
            last = Some(obs);
        }
        stats("observe: ray-cast render", 1e3, "ms", render)?;
        stats("observe: back-projection", 1e3, "ms", back)?;
        stats("observe: FPS downsampling", 1e3, "ms", sample)?;
        stats("observe: labels", 1e3, "ms", label)?;
        stats("observe: total", 1e3, "ms", total)?;
        let obs = last.expect("at least one observation");
        let mut lt = Vec::new();
        for _ in 0..200 {
            let t = Instant::now();
            let l = compute_labels(&obs.axis, &obs.points, &obs.mask)?;
            lt.push(t.elapsed().as_secs_f64());
            std::hint::black_box(l);
        }
        stats(
            &format!("labels ({} points)", obs.points.len()),
            1e6,
            "us",
            lt,
        )?;
        outln!(
            "points: {} sampled from {} candidates; {} on the target part",
            obs.points.len(),
            obs.candidates,
            obs.mask.iter().filter(|m| **m).count()
        )?;

        // Closed loop: one FlowBot++ episode; tick time without physics, and the episode's wall
        // time against pure physics stepping of the same simulated time.
        let ctrl = flowbot_controller::runtime::ControllerConfig::default();
        let ep = flowbot_twin::episode::EpisodeConfig {
            keep_trace: false,
            record_commands: true,
            ..Default::default()
        };
        let r = flowbot_twin::episode::run_episode(&cfg, &ctrl, &ep)?;
        stats(
            "controller tick (no physics)",
            1e-3,
            "us",
            r.tick_ns.iter().map(|n| *n as f64).collect(),
        )?;
        // Baseline 1: the same commands replayed into a fresh twin (same contacts, same
        // simulated time; no controller, perception or metrics).
        let replay = flowbot_twin::episode::replay_commands(
            &cfg,
            ep.faults,
            &r.commands,
            1.0 / ctrl.rate_hz,
        )?;
        // Baseline 2: holding the start pose for the same simulated time (no contacts).
        let mut phys = Twin::new(&cfg)?;
        let q = phys.arm_qpos();
        phys.set_command(&JointCommand::hold(q, 0.02))?;
        let steps = (r.metrics.sim_time_s / phys.timestep_s()).round() as usize;
        let t = Instant::now();
        phys.step_n(steps)?;
        let hold = t.elapsed().as_secs_f64();
        let m = &r.metrics;
        outln!(
            "{:<28} {:.3} s wall for {:.2} s simulated ({} replans, success {})",
            "episode (flowbot_pp)",
            m.wall_time_s,
            m.sim_time_s,
            m.replans,
            m.success
        )?;
        outln!(
            "{:<28} set-up {:.3} s, physics {:.3} s, observation {:.3} s, planning {:.3} s, ticks and metrics {:.3} s",
            "  of which",
            m.setup_wall_s,
            m.physics_wall_s,
            m.observe_wall_s,
            m.plan_wall_s,
            m.wall_time_s - m.setup_wall_s - m.physics_wall_s - m.observe_wall_s - m.plan_wall_s
        )?;
        outln!(
            "{:<28} {:.3} s; ratio {:.2}",
            "  replayed commands only",
            replay,
            m.wall_time_s / replay
        )?;
        outln!(
            "{:<28} {:.3} s; ratio {:.2}",
            "  holding still, no contact",
            hold,
            m.wall_time_s / hold
        )?;
        Ok(())
    }
}
