//! `flowbot eval`: parts × policies × seeds, in parallel, resumable.

use std::collections::{BTreeMap, HashSet};
use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::sync::Mutex;

use anyhow::{Context, Result};
use clap::Args;
use flowbot_controller::runtime::Policy;
use flowbot_twin::episode::run_episode;
use flowbot_twin::variation::varied_scene;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::episode_args::{EpisodeArgs, parse_policy};
use crate::SceneArgs;

/// Evaluate policies over seeded scene variations.
///
/// Every finished episode is appended to OUT/results.jsonl at once, so an interrupted run
/// continues where it stopped (episodes already there are skipped). At the end it writes
/// results.csv, summary.json and table.md (normalized distance and success rate per policy and
/// part, the layout of the paper's tables).
#[derive(Debug, Args)]
pub struct EvalCmd {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    episode: EpisodeArgs,
    /// Parts to open (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "door,drawer")]
    parts: Vec<String>,
    /// Policies (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "flowbot_pp", value_parser = parse_policy)]
    policies: Vec<Policy>,
    /// Number of seeds (1 … N).
    #[arg(long, default_value_t = 10)]
    seeds: u64,
    /// Output folder.
    #[arg(long, short, default_value = "out/eval")]
    out: PathBuf,
    /// Start from scratch instead of resuming.
    #[arg(long)]
    fresh: bool,
}

/// Per (policy, part) totals: episodes, Σ normalized distance, successes, limit violations,
/// Σ wall time.
type Agg = (usize, f64, usize, usize, f64);

/// One finished episode.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Row {
    part: String,
    policy: String,
    seed: u64,
    normalized_distance: f64,
    success: bool,
    sim_time_s: f64,
    wall_time_s: f64,
    replans: usize,
    ee_path_length_m: f64,
    part_velocity_sign_changes: usize,
    peak_force_n: f64,
    limit_violations: usize,
    fault: Option<String>,
}

impl EvalCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        anyhow::ensure!(self.seeds > 0, "--seeds must be at least 1");
        let base = super::load_config(&self.scene)?;
        std::fs::create_dir_all(&self.out)
            .with_context(|| format!("creating {}", self.out.display()))?;
        let jsonl = self.out.join("results.jsonl");
        if self.fresh {
            let _ = std::fs::remove_file(&jsonl);
        }
        let mut done: Vec<Row> = Vec::new();
        if let Ok(f) = std::fs::File::open(&jsonl) {
            for (n, line) in std::io::BufReader::new(f).lines().enumerate() {
                let line = line?;
                if line.trim().is_empty() {
                    continue;
                }
                match serde_json::from_str::<Row>(&line) {
                    Ok(r) => done.push(r),
                    Err(e) => eprintln!(
                        "{}:{}: skipping an unreadable line ({e})",
                        jsonl.display(),
                        n + 1
                    ),
                }
            }
        }
        let have: HashSet<(String, String, u64)> = done
            .iter()
            .map(|r| (r.part.clone(), r.policy.clone(), r.seed))
            .collect();
        let mut jobs = Vec::new();
        for part in &self.parts {
            for policy in &self.policies {
                for seed in 1..=self.seeds {
                    if !have.contains(&(part.clone(), policy.name().to_string(), seed)) {
                        jobs.push((part.clone(), *policy, seed));
                    }
                }
            }
        }
        // Check the configuration once before starting the pool.
        for policy in &self.policies {
            self.episode.controller(*policy)?;
        }
        println!(
            "{} episodes to run ({} already in {})",
            jobs.len(),
            done.len(),
            jsonl.display()
        );
        let bar = ProgressBar::new(jobs.len() as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} episodes, {elapsed} elapsed, eta {eta} {msg}",
            )
            .expect("template"),
        );
        let sink = Mutex::new(
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&jsonl)
                .with_context(|| format!("opening {}", jsonl.display()))?,
        );
        let new_rows: Vec<Result<Row>> = jobs
            .par_iter()
            .map(|(part, policy, seed)| {
                let mut scene = varied_scene(&base, *seed);
                scene.task.part = part.clone();
                let ctrl = self.episode.controller(*policy)?;
                let ep = self.episode.episode(*seed, false)?;
                let r = run_episode(&scene, &ctrl, &ep)
                    .with_context(|| format!("{part} / {} / seed {seed}", policy.name()))?;
                let m = r.metrics;
                let row = Row {
                    part: part.clone(),
                    policy: policy.name().into(),
                    seed: *seed,
                    normalized_distance: m.normalized_distance,
                    success: m.success,
                    sim_time_s: m.sim_time_s,
                    wall_time_s: m.wall_time_s,
                    replans: m.replans,
                    ee_path_length_m: m.ee_path_length_m,
                    part_velocity_sign_changes: m.part_velocity_sign_changes,
                    peak_force_n: m.peak_force_n,
                    limit_violations: m.limit_violations,
                    fault: m.fault,
                };
                let line = serde_json::to_string(&row)?;
                let mut f = sink.lock().expect("sink lock");
                writeln!(f, "{line}")?;
                f.flush()?;
                bar.inc(1);
                Ok(row)
            })
            .collect();
        bar.finish();
        for r in new_rows {
            match r {
                Ok(row) => done.push(row),
                Err(e) => eprintln!("episode failed to run: {e:#}"),
            }
        }
        done.sort_by(|a, b| (&a.part, &a.policy, a.seed).cmp(&(&b.part, &b.policy, b.seed)));
        // CSV.
        let mut csv = String::from(
            "part,policy,seed,normalized_distance,success,sim_time_s,wall_time_s,replans,ee_path_length_m,part_velocity_sign_changes,peak_force_n,limit_violations,fault\n",
        );
        for r in &done {
            csv += &format!(
                "{},{},{},{:.6},{},{:.3},{:.3},{},{:.4},{},{:.2},{},{}\n",
                r.part,
                r.policy,
                r.seed,
                r.normalized_distance,
                r.success,
                r.sim_time_s,
                r.wall_time_s,
                r.replans,
                r.ee_path_length_m,
                r.part_velocity_sign_changes,
                r.peak_force_n,
                r.limit_violations,
                r.fault.as_deref().unwrap_or("").replace(',', ";")
            );
        }
        std::fs::write(self.out.join("results.csv"), csv)?;
        // Aggregates.
        let mut agg: BTreeMap<(String, String), Agg> = BTreeMap::new();
        for r in &done {
            let e = agg.entry((r.policy.clone(), r.part.clone())).or_default();
            e.0 += 1;
            e.1 += r.normalized_distance;
            e.2 += r.success as usize;
            e.3 += r.limit_violations;
            e.4 += r.wall_time_s;
        }
        let parts: Vec<String> = self.parts.clone();
        let policies: Vec<String> = self.policies.iter().map(|p| p.name().to_string()).collect();
        let cell = |p: &str, part: &str, f: &dyn Fn(&Agg) -> String| {
            agg.get(&(p.to_string(), part.to_string()))
                .map(f)
                .unwrap_or_else(|| "—".into())
        };
        let table = |title: &str, f: &dyn Fn(&Agg) -> String| {
            let mut t = format!(
                "## {title}\n\n| method | {} |\n|---|{}\n",
                parts.join(" | "),
                "---|".repeat(parts.len())
            );
            for p in &policies {
                let cells: Vec<String> = parts.iter().map(|part| cell(p, part, f)).collect();
                t += &format!("| {p} | {} |\n", cells.join(" | "));
            }
            t
        };
        let mut md = table("Normalized distance ↓ (mean over seeds)", &|a| {
            format!("{:.3}", a.1 / a.0 as f64)
        });
        md += "\n";
        md += &table("Success rate ↑ (normalized distance ≤ 0.1)", &|a| {
            format!("{:.0} % ({}/{})", 100.0 * a.2 as f64 / a.0 as f64, a.2, a.0)
        });
        let violations: usize = done.iter().map(|r| r.limit_violations).sum();
        md += &format!(
            "\n{} episodes; limit violations over all episodes: {violations}.\n",
            done.len()
        );
        std::fs::write(self.out.join("table.md"), &md)?;
        let summary: Vec<_> = agg
            .iter()
            .map(|((p, part), a)| serde_json::json!({"policy": p, "part": part, "episodes": a.0, "mean_normalized_distance": a.1 / a.0 as f64, "success_rate": a.2 as f64 / a.0 as f64, "limit_violations": a.3, "mean_wall_time_s": a.4 / a.0 as f64}))
            .collect();
        std::fs::write(
            self.out.join("summary.json"),
            serde_json::to_string_pretty(&summary)?,
        )?;
        println!("{md}");
        println!(
            "wrote {}/{{results.jsonl, results.csv, summary.json, table.md}}",
            self.out.display()
        );
        Ok(())
    }
}
