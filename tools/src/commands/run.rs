//! `flowbot run`: one closed-loop episode.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use flowbot_controller::runtime::Policy;
use flowbot_tools::outln;
use flowbot_tools::output::{AtomicFile, check_folder, prepare_folder, remove_stale, write_atomic};
use flowbot_twin::episode::run_episode_with;
use flowbot_twin::variation::varied_scene;
use serde_json::json;

use super::episode_args::{EpisodeArgs, PerceptionChoice, parse_perception, parse_policy};
use crate::SceneArgs;

/// Run one episode and write its trace, replans and summary.
///
/// Writes into OUT: trace.csv (one row per control tick: time, phase, joints, commands, grasp-site
/// position, part joint value and velocity, gripper opening), replans.json (per-replan articulation
/// estimates and grasp), fault.json (when a reflex fired: the last 50 cycles), summary.json.
#[derive(Debug, Args)]
pub struct RunCmd {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    episode: EpisodeArgs,
    /// Policy: flowbot_pp, ap_only, flowbot3d, open_loop, normal_direction.
    #[arg(long, default_value = "flowbot_pp", value_parser = parse_policy)]
    policy: Policy,
    /// Perception: `learned` (FlowProjNet with the shipped weights, or --weights) or `oracle`.
    #[arg(long, default_value = "learned", value_parser = parse_perception)]
    perception: PerceptionChoice,
    /// Scene variation seed (0: the scene exactly as configured).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder.
    #[arg(long, short, default_value = "out/run")]
    out: PathBuf,
}

impl RunCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        let base = super::load_config(&self.scene)?;
        let scene = varied_scene(&base, self.seed);
        let ctrl = self.episode.controller(self.policy)?;
        let ep = self.episode.episode(self.seed, true)?;
        let mut learned = match self.perception {
            PerceptionChoice::Learned => Some(self.episode.learned()?),
            PerceptionChoice::Oracle => None,
        };
        // Every input is checked first; then the output folder, before the episode, so that no
        // work is lost to it (created once the episode has run).
        check_folder(&self.out)?;
        let p = learned
            .as_mut()
            .map(|m| m as &mut dyn flowbot_controller::perception::Perception);
        let r = run_episode_with(&scene, &ctrl, &ep, p)?;
        prepare_folder(&self.out)?;
        // Every file is written under a temporary name and renamed, so a kill mid-write never
        // leaves a mix of two runs; a fault.json of an earlier run is removed.
        let path = self.out.join("trace.csv");
        let mut w = AtomicFile::create(&path)?;
        let mut header = vec!["time_s".to_string(), "phase".into()];
        for p in ["q", "cmd_q", "cmd_effort"] {
            header.extend((0..7).map(|i| format!("{p}{i}")));
        }
        header.extend(["ee_x", "ee_y", "ee_z", "part_q", "part_qd", "gripper_m"].map(String::from));
        writeln!(w, "{}", header.join(","))?;
        for t in &r.trace {
            let mut row = vec![format!("{:.3}", t.time_s), t.phase.to_string()];
            row.extend(
                t.q.iter()
                    .chain(&t.cmd_q)
                    .chain(&t.cmd_effort)
                    .chain(&t.ee)
                    .chain([t.part_q, t.part_qd, t.gripper_m].iter())
                    .map(|v| format!("{v:.6}")),
            );
            writeln!(w, "{}", row.join(","))?;
        }
        w.commit()?;
        write_atomic(
            &self.out.join("replans.json"),
            &serde_json::to_vec_pretty(&r.replans)?,
        )?;
        let fault_path = self.out.join("fault.json");
        match &r.fault {
            Some(f) => write_atomic(&fault_path, &serde_json::to_vec_pretty(f)?)?,
            None => remove_stale(&fault_path)?,
        }
        let summary = json!({
            "policy": self.policy.name(),
            "perception": self.perception.name(),
            "part": scene.task.part,
            "seed": self.seed,
            "horizon": ctrl.horizon_steps,
            "metrics": r.metrics,
            "files": if r.fault.is_some() {
                &["trace.csv", "replans.json", "summary.json", "fault.json"][..]
            } else {
                &["trace.csv", "replans.json", "summary.json"][..]
            },
        });
        let text = serde_json::to_string_pretty(&summary)?;
        write_atomic(&self.out.join("summary.json"), text.as_bytes())?;
        outln!("{text}")?;
        outln!(
            "wrote {}/{{trace.csv, replans.json, summary.json{}}}",
            self.out.display(),
            if r.fault.is_some() {
                ", fault.json"
            } else {
                ""
            }
        )?;
        Ok(())
    }
}
