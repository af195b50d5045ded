//! `flowbot eval`: parts × policies × seeds, in parallel, resumable.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use flowbot_controller::runtime::Policy;
use flowbot_tools::outln;
use flowbot_tools::output::{prepare_folder, remove_stale, write_atomic};
use flowbot_tools::results_log::ResultsLog;
use flowbot_tools::settings_digest::Settings;
use flowbot_twin::episode::run_episode_with;
use flowbot_twin::variation::varied_scene;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::episode_args::{EpisodeArgs, PerceptionChoice, parse_perception, parse_policy};
use crate::SceneArgs;

/// Evaluate policies over seeded scene variations.
///
/// Every finished episode is appended to OUT/results.jsonl at once, with the digest of the
/// settings that made it, so an interrupted run continues where it stopped (episodes already
/// there with the same settings are skipped; rows made with other settings are refused unless
/// --fresh). It exits non-zero when any requested episode did not run. At the end it writes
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
    /// Perceptions to compare (comma separated): `learned` (FlowProjNet) and/or `oracle` (the
    /// twin's ground truth, with the noise options).
    #[arg(long, value_delimiter = ',', default_value = "learned", value_parser = parse_perception)]
    perceptions: Vec<PerceptionChoice>,
    /// Number of seeds (1 … N, N ≤ 10,000).
    #[arg(long, default_value_t = 10)]
    seeds: u64,
    /// Output folder.
    #[arg(long, short, default_value = "out/eval")]
    out: PathBuf,
    /// Start from scratch instead of resuming (removes OUT's results, also those made with
    /// other settings).
    #[arg(long)]
    fresh: bool,
    /// Benchmark instances instead of cabinet parts: every instance of this split
    /// (train, test_instance, test_category, or all).
    #[arg(long)]
    split: Option<String>,
    /// Benchmark instances of these categories (comma separated; with --split, both filters apply).
    #[arg(long, value_delimiter = ',')]
    categories: Vec<String>,
    /// Benchmark instances by id (comma separated).
    #[arg(long, value_delimiter = ',')]
    instances: Vec<String>,
}

/// What one episode opens: a part of the configured scene, or a benchmark instance.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Unit {
    Part(String),
    Instance(String),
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
    /// Lost grasps recovered (rows written before the regrasp existed: 0).
    #[serde(default)]
    regrasps: usize,
    /// Stalls recovered (rows written before the stall recovery existed: 0).
    #[serde(default)]
    stall_recoveries: usize,
    ee_path_length_m: f64,
    part_velocity_sign_changes: usize,
    peak_force_n: f64,
    limit_violations: usize,
    fault: Option<String>,
    /// Benchmark instance id (benchmark mode).
    #[serde(default)]
    instance: Option<String>,
    /// Its category.
    #[serde(default)]
    category: Option<String>,
    /// Its split.
    #[serde(default)]
    split: Option<String>,
    /// Perception (`learned` or `oracle`; rows written before the learned model existed are
    /// oracle rows).
    #[serde(default = "oracle_name")]
    perception: String,
    /// Digest of the settings that made this row ([`Settings::digest`]; rows written before
    /// the digest existed: none, and they are never reused).
    #[serde(default)]
    settings: Option<String>,
}

/// The most seeds one evaluation takes.
const MAX_SEEDS: u64 = 10_000;

/// The settings file beside the results: digest → the settings it was made from.
const SETTINGS_FILE: &str = "settings.json";

/// `items` with repeats removed (the first of each kept, in order); the repeats are named on
/// standard error.
fn deduplicated<T: PartialEq + Clone>(
    items: &[T],
    flag: &str,
    name: impl Fn(&T) -> String,
) -> Vec<T> {
    let mut out: Vec<T> = Vec::new();
    for i in items {
        if out.contains(i) {
            eprintln!("{flag}: '{}' given more than once; it runs once", name(i));
        } else {
            out.push(i.clone());
        }
    }
    out
}

fn oracle_name() -> String {
    PerceptionChoice::Oracle.name().to_string()
}

impl Row {
    /// Policy and perception, as the tables' method column.
    fn method(&self) -> String {
        format!("{} ({})", self.policy, self.perception)
    }

    fn unit(&self) -> Unit {
        match &self.instance {
            Some(i) => Unit::Instance(i.clone()),
            None => Unit::Part(self.part.clone()),
        }
    }

    /// Column of the tables: the category in benchmark mode, else the part.
    fn column(&self) -> String {
        self.category.clone().unwrap_or_else(|| self.part.clone())
    }
}

impl EvalCmd {
    /// The units to evaluate: benchmark instances when --split, --categories or --instances is
    /// given, else the configured scene's parts.
    fn units(&self) -> Result<Vec<Unit>> {
        use flowbot_objects::benchmark::{Category, Split, ids_in, parse_id};
        if self.split.is_none() && self.categories.is_empty() && self.instances.is_empty() {
            return Ok(self.parts.iter().cloned().map(Unit::Part).collect());
        }
        let split = match self.split.as_deref() {
            None | Some("all") => None,
            Some(s) => Some(Split::from_name(s).with_context(|| {
                format!("--split {s}: expected train, test_instance, test_category or all")
            })?),
        };
        let mut ids = Vec::new();
        for id in &self.instances {
            parse_id(id)?;
            ids.push(id.clone());
        }
        if self.split.is_some() || !self.categories.is_empty() {
            let cats: Vec<Option<Category>> = if self.categories.is_empty() {
                vec![None]
            } else {
                self.categories
                    .iter()
                    .map(|c| {
                        Category::from_name(c).map(Some).with_context(|| {
                            format!(
                                "--categories: unknown category '{c}'; known: {}",
                                Category::ALL.map(|c| c.name()).join(", ")
                            )
                        })
                    })
                    .collect::<Result<_>>()?
            };
            for c in cats {
                ids.extend(ids_in(split, c));
            }
        }
        ids.sort();
        ids.dedup();
        anyhow::ensure!(!ids.is_empty(), "no benchmark instance matches the filters");
        Ok(ids.into_iter().map(Unit::Instance).collect())
    }

    /// The settings that decide the results of `policy`'s episodes (see [`Settings`]).
    fn settings(
        &self,
        base: &flowbot_twin::SceneConfig,
        policy: Policy,
        weights: &serde_json::Value,
    ) -> Result<Settings> {
        // The part comes from --parts (or the instance), not from the base scene.
        let mut scene = base.clone();
        scene.task.part.clear();
        let ctrl = self.episode.controller(policy)?;
        let episode = self.episode.episode(0, false)?;
        Ok(Settings::default()
            .with("scene", serde_json::to_value(&scene)?)
            .with("controller", serde_json::to_value(&ctrl)?)
            .with("episode", serde_json::to_value(&episode)?)
            .with("perception", weights.clone()))
    }

    /// Check everything an episode needs before the first one starts: options, controller
    /// configurations, the parts of the scene (each compiled once) and the instances.
    fn check_before_start(&self, base: &flowbot_twin::SceneConfig, units: &[Unit]) -> Result<()> {
        self.episode.episode(1, false)?;
        for policy in &self.policies {
            self.episode.controller(*policy)?;
        }
        for unit in units {
            match unit {
                Unit::Part(part) => {
                    let mut scene = varied_scene(base, 1);
                    scene.task.part = part.clone();
                    flowbot_twin::Twin::new(&scene).with_context(|| format!("--parts {part}"))?;
                }
                Unit::Instance(id) => {
                    flowbot_twin::SceneConfig::for_instance(id)?;
                }
            }
        }
        Ok(())
    }

    /// Run the command.
    pub fn run(mut self) -> Result<()> {
        anyhow::ensure!(
            (1..=MAX_SEEDS).contains(&self.seeds),
            "--seeds {}: must be within 1 … {MAX_SEEDS}",
            self.seeds
        );
        self.parts = deduplicated(&self.parts, "--parts", |p| p.clone());
        self.policies = deduplicated(&self.policies, "--policies", |p| p.name().into());
        self.perceptions = deduplicated(&self.perceptions, "--perceptions", |p| p.name().into());
        let base = super::load_config(&self.scene)?;
        let units = self.units()?;
        // Everything is checked before any work starts (and before the output is touched).
        self.check_before_start(&base, &units)?;
        let learned = if self.perceptions.contains(&PerceptionChoice::Learned) {
            Some(self.episode.learned()?)
        } else {
            None
        };
        let weights = self.episode.weights_settings()?;
        let mut settings: BTreeMap<String, Settings> = BTreeMap::new();
        let mut digest_of: BTreeMap<String, String> = BTreeMap::new();
        for policy in Policy::ALL {
            let s = self.settings(&base, policy, &weights)?;
            digest_of.insert(policy.name().to_string(), s.digest());
            if self.policies.contains(&policy) {
                settings.insert(s.digest(), s);
            }
        }
        prepare_folder(&self.out)?;
        let jsonl = self.out.join("results.jsonl");
        let settings_path = self.out.join(SETTINGS_FILE);
        if self.fresh {
            for f in [
                "results.jsonl",
                "results.csv",
                "summary.json",
                "table.md",
                SETTINGS_FILE,
            ] {
                remove_stale(&self.out.join(f))?;
            }
        }
        let (log, mut done, note) = ResultsLog::open::<Row>(&jsonl)?;
        if let Some(note) = note {
            eprintln!("{note}");
        }
        check_same_settings(&done, &digest_of, &settings, &settings_path, &jsonl)?;
        let mut recorded: BTreeMap<String, Settings> = read_settings(&settings_path)?;
        recorded.extend(settings.clone());
        write_atomic(&settings_path, &serde_json::to_vec_pretty(&recorded)?)?;
        let have: HashSet<(Unit, String, u64)> = done
            .iter()
            .map(|r| (r.unit(), r.method(), r.seed))
            .collect();
        let benchmark = matches!(units.first(), Some(Unit::Instance(_)));
        // A benchmark instance is its own variation: one episode per instance and policy.
        let seeds: Vec<u64> = if benchmark {
            vec![0]
        } else {
            (1..=self.seeds).collect()
        };
        let mut jobs = Vec::new();
        for unit in &units {
            for policy in &self.policies {
                for perception in &self.perceptions {
                    for seed in &seeds {
                        let method = format!("{} ({})", policy.name(), perception.name());
                        if !have.contains(&(unit.clone(), method, *seed)) {
                            jobs.push((unit.clone(), *policy, *perception, *seed));
                        }
                    }
                }
            }
        }
        outln!(
            "{} episodes to run ({} already in {})",
            jobs.len(),
            done.len(),
            jsonl.display()
        )?;
        let bar = ProgressBar::new(jobs.len() as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} episodes, {elapsed} elapsed, eta {eta} {msg}",
            )
            .expect("template"),
        );
        let new_rows: Vec<Result<Row>> = jobs
            .par_iter()
            .map(|(unit, policy, perception, seed)| {
                let (scene, entry) = match unit {
                    Unit::Part(part) => {
                        let mut scene = varied_scene(&base, *seed);
                        scene.task.part = part.clone();
                        (scene, None)
                    }
                    Unit::Instance(id) => {
                        let mut scene = flowbot_twin::SceneConfig::for_instance(id)?;
                        scene.camera = base.camera.clone();
                        scene.physics = base.physics.clone();
                        scene.observation = base.observation.clone();
                        let entry = flowbot_objects::benchmark::instance(id)?.entry;
                        (scene, Some(entry))
                    }
                };
                let label = match unit {
                    Unit::Part(p) => p.clone(),
                    Unit::Instance(i) => i.clone(),
                };
                let ctrl = self.episode.controller(*policy)?;
                let ep = self.episode.episode(*seed, false)?;
                let mut model = learned.clone();
                let p = match perception {
                    PerceptionChoice::Learned => model
                        .as_mut()
                        .map(|m| m as &mut dyn flowbot_controller::perception::Perception),
                    PerceptionChoice::Oracle => None,
                };
                let r = run_episode_with(&scene, &ctrl, &ep, p).with_context(|| {
                    format!(
                        "{label} / {} / {} / seed {seed}",
                        policy.name(),
                        perception.name()
                    )
                })?;
                let m = r.metrics;
                let row = Row {
                    part: scene.task.part.clone(),
                    policy: policy.name().into(),
                    seed: *seed,
                    normalized_distance: m.normalized_distance,
                    success: m.success,
                    sim_time_s: m.sim_time_s,
                    wall_time_s: m.wall_time_s,
                    replans: m.replans,
                    regrasps: m.regrasps,
                    stall_recoveries: m.stall_recoveries,
                    ee_path_length_m: m.ee_path_length_m,
                    part_velocity_sign_changes: m.part_velocity_sign_changes,
                    peak_force_n: m.peak_force_n,
                    limit_violations: m.limit_violations,
                    fault: m.fault,
                    instance: entry.as_ref().map(|e| e.id.clone()),
                    category: entry.as_ref().map(|e| e.category.name().to_string()),
                    split: entry.as_ref().map(|e| e.split.name().to_string()),
                    perception: perception.name().to_string(),
                    settings: digest_of.get(policy.name()).cloned(),
                };
                log.append(&row)?;
                bar.inc(1);
                Ok(row)
            })
            .collect();
        bar.finish();
        let mut failed = Vec::new();
        for r in new_rows {
            match r {
                Ok(row) => done.push(row),
                Err(e) => {
                    eprintln!("episode failed to run: {e:#}");
                    failed.push(format!("{e:#}"));
                }
            }
        }
        // Report on the requested units only (the JSONL may hold others from earlier runs).
        let wanted: HashSet<&Unit> = units.iter().collect();
        done.retain(|r| wanted.contains(&r.unit()));
        done.sort_by_key(|r| (r.unit(), r.method(), r.seed));
        // CSV.
        let mut csv = String::from(
            "part,policy,seed,normalized_distance,success,sim_time_s,wall_time_s,replans,regrasps,stall_recoveries,ee_path_length_m,part_velocity_sign_changes,peak_force_n,limit_violations,fault,instance,category,split,perception\n",
        );
        for r in &done {
            csv += &format!(
                "{},{},{},{:.6},{},{:.3},{:.3},{},{},{},{:.4},{},{:.2},{},{},{},{},{},{}\n",
                r.part,
                r.policy,
                r.seed,
                r.normalized_distance,
                r.success,
                r.sim_time_s,
                r.wall_time_s,
                r.replans,
                r.regrasps,
                r.stall_recoveries,
                r.ee_path_length_m,
                r.part_velocity_sign_changes,
                r.peak_force_n,
                r.limit_violations,
                r.fault.as_deref().unwrap_or("").replace(',', ";"),
                r.instance.as_deref().unwrap_or(""),
                r.category.as_deref().unwrap_or(""),
                r.split.as_deref().unwrap_or(""),
                r.perception
            );
        }
        write_atomic(&self.out.join("results.csv"), csv.as_bytes())?;
        // Aggregates per (group, policy, column): the group is the split in benchmark mode.
        let mut agg: BTreeMap<(String, String, String), Agg> = BTreeMap::new();
        for r in &done {
            let group = r.split.clone().unwrap_or_default();
            let e = agg.entry((group, r.method(), r.column())).or_default();
            e.0 += 1;
            e.1 += r.normalized_distance;
            e.2 += r.success as usize;
            e.3 += r.limit_violations;
            e.4 += r.wall_time_s;
        }
        // Table rows: every (policy, perception) asked for, in the order given.
        let policies: Vec<String> = self
            .policies
            .iter()
            .flat_map(|p| {
                self.perceptions
                    .iter()
                    .map(move |q| format!("{} ({})", p.name(), q.name()))
            })
            .collect();
        let groups: Vec<(String, &str)> = if benchmark {
            [
                ("test_instance", "Training categories, novel instances"),
                ("test_category", "Held-out categories"),
                ("train", "Training categories, training instances"),
            ]
            .into_iter()
            .filter(|(g, _)| done.iter().any(|r| r.split.as_deref() == Some(*g)))
            .map(|(g, t)| (g.to_string(), t))
            .collect()
        } else {
            vec![(String::new(), "")]
        };
        let mut md = String::new();
        for (group, title) in &groups {
            // Columns in benchmark order (categories) or in the order given (parts).
            let columns: Vec<String> = if benchmark {
                flowbot_objects::benchmark::Category::ALL
                    .iter()
                    .map(|c| c.name().to_string())
                    .filter(|c| agg.keys().any(|(g, _, col)| g == group && col == c))
                    .collect()
            } else {
                self.parts.clone()
            };
            let cell = |p: &str, col: &str, f: &dyn Fn(&Agg) -> String| {
                agg.get(&(group.clone(), p.to_string(), col.to_string()))
                    .map(f)
                    .unwrap_or_else(|| "—".into())
            };
            let table = |name: &str, f: &dyn Fn(&Agg) -> String, mean: &dyn Fn(&Agg) -> f64| {
                let heading = if title.is_empty() {
                    format!("## {name}\n\n")
                } else {
                    format!("## {title}: {name}\n\n")
                };
                let avg = if benchmark { " mean |" } else { "" };
                let mut t = format!(
                    "{heading}| method | {} |{avg}\n|---|{}{}\n",
                    columns.join(" | "),
                    "---|".repeat(columns.len()),
                    if benchmark { "---|" } else { "" }
                );
                for p in &policies {
                    let cells: Vec<String> = columns.iter().map(|c| cell(p, c, f)).collect();
                    let m = if benchmark {
                        // Mean over categories (each category weighs the same, as in the paper).
                        let v: Vec<f64> = columns
                            .iter()
                            .filter_map(|c| agg.get(&(group.clone(), p.clone(), c.clone())))
                            .map(mean)
                            .collect();
                        format!(" {:.3} |", v.iter().sum::<f64>() / v.len().max(1) as f64)
                    } else {
                        String::new()
                    };
                    t += &format!("| {p} | {} |{m}\n", cells.join(" | "));
                }
                t
            };
            md += &table(
                "Normalized distance ↓ (mean over episodes)",
                &|a| format!("{:.3}", a.1 / a.0 as f64),
                &|a| a.1 / a.0 as f64,
            );
            md += "\n";
            md += &table(
                "Success rate ↑ (normalized distance ≤ 0.1)",
                &|a| format!("{:.0} % ({}/{})", 100.0 * a.2 as f64 / a.0 as f64, a.2, a.0),
                &|a| a.2 as f64 / a.0 as f64,
            );
            md += "\n";
        }
        let violations: usize = done.iter().map(|r| r.limit_violations).sum();
        md += &format!(
            "{} episodes; limit violations over all episodes: {violations}.\n",
            done.len()
        );
        write_atomic(&self.out.join("table.md"), md.as_bytes())?;
        let summary: Vec<_> = agg
            .iter()
            .map(|((g, p, col), a)| serde_json::json!({"split": g, "method": p, "part_or_category": col, "episodes": a.0, "mean_normalized_distance": a.1 / a.0 as f64, "success_rate": a.2 as f64 / a.0 as f64, "limit_violations": a.3, "mean_wall_time_s": a.4 / a.0 as f64}))
            .collect();
        write_atomic(
            &self.out.join("summary.json"),
            &serde_json::to_vec_pretty(&summary)?,
        )?;
        outln!("{md}")?;
        outln!(
            "wrote {}/{{results.jsonl, results.csv, summary.json, table.md, {SETTINGS_FILE}}}",
            self.out.display()
        )?;
        if !failed.is_empty() {
            anyhow::bail!(
                "{} of {} requested episodes did not run (their rows are missing from the tables; \
                 a rerun retries them); the first: {}",
                failed.len(),
                jobs.len(),
                failed[0]
            );
        }
        Ok(())
    }
}

/// The settings recorded in OUT/settings.json (none when it is not there).
fn read_settings(path: &Path) -> Result<BTreeMap<String, Settings>> {
    match std::fs::read(path) {
        Ok(bytes) => serde_json::from_slice(&bytes)
            .with_context(|| format!("{}: not a settings record", path.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(BTreeMap::new()),
        Err(e) => Err(e).with_context(|| format!("reading {}", path.display())),
    }
}

/// Refuse to resume from rows made with other settings than those asked for now, naming
/// what differs (from OUT/settings.json, when the old settings are recorded there).
fn check_same_settings(
    done: &[Row],
    digest_of: &BTreeMap<String, String>,
    now: &BTreeMap<String, Settings>,
    settings_path: &Path,
    jsonl: &Path,
) -> Result<()> {
    let stale: Vec<&Row> = done
        .iter()
        .filter(|r| r.settings.is_none() || r.settings.as_ref() != digest_of.get(&r.policy))
        .collect();
    let Some(first) = stale.first() else {
        return Ok(());
    };
    let recorded = read_settings(settings_path).unwrap_or_default();
    let differs = match (
        first.settings.as_ref().and_then(|d| recorded.get(d)),
        digest_of
            .get(&first.policy)
            .and_then(|d| now.get(d))
            .or_else(|| now.values().next()),
    ) {
        (Some(old), Some(new)) => format!("differs in: {}", old.differences(new).join(", ")),
        _ => match &first.settings {
            Some(d) => format!(
                "made with settings {d}, not recorded in {}",
                settings_path.display()
            ),
            None => "made before settings were recorded".to_string(),
        },
    };
    anyhow::bail!(
        "{}: {} of its {} rows were made with other settings than these ({differs}); resuming \
         would mix two experiments: rerun with --fresh to start over, or choose another --out",
        jsonl.display(),
        stale.len(),
        done.len()
    )
}
