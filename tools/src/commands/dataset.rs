//! `flowbot dataset`: FlowProjNet training data from the benchmark (parallel, resumable).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use flowbot_tools::outln;
use flowbot_twin::dataset::{DatasetSplit, GeneratorSettings, generate};
use indicatif::{ProgressBar, ProgressStyle};

/// Generate the FlowProjNet dataset: per benchmark instance, observations from random joint
/// openings and camera poses around the default view, with part masks and Articulation Flow /
/// Projection labels.
///
/// Writes OUT/<split>/<instance>.safetensors (one shard per instance) and OUT/index.json (see
/// `flowbot_flowprojnet::dataset` for the format). A rerun keeps the shards that are already
/// there and valid, so an interrupted run continues where it stopped.
#[derive(Debug, Args)]
pub struct DatasetCmd {
    /// Output folder.
    #[arg(long, short)]
    out: PathBuf,
    /// Samples attempted per instance (1 … 10,000).
    #[arg(long, default_value_t = 100)]
    samples_per_instance: usize,
    /// Points per sample (farthest point sampling; fewer visible points are padded; 64 …
    /// 16,384).
    #[arg(long, default_value_t = 1200)]
    points: usize,
    /// Seed of every random choice (openings, camera poses).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Splits to generate (comma separated): train, val, test.
    #[arg(long, value_delimiter = ',', default_value = "train,val,test")]
    splits: Vec<String>,
    /// At most this many instances per split, taken round-robin over its categories (quick runs).
    #[arg(long, value_name = "N")]
    limit_instances: Option<usize>,
    /// Worker threads, one compiled scene each (0: one per core; at most 256).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Skip samples whose target part shows fewer points than this (at most --points).
    #[arg(long, default_value_t = 20)]
    min_part_points: usize,
    /// Probability that a sample is observed with the arm holding the target part's handle (as
    /// in the closed loop's replanning observations) instead of at its start pose.
    #[arg(long, default_value_t = 0.5)]
    hold_probability: f64,
    /// Instances of each training variant (further shapes of training categories, never used by
    /// the benchmark's episodes: a storage-furniture flap, a kettle's lift-off lid, a camping
    /// kettle's bail, a pocket-sized clamshell, a storage bin's lift-off lid) added to the
    /// training split.
    #[arg(long, default_value_t = 0, value_name = "N")]
    variant_instances: usize,
    /// Only these training variants, by id prefix, comma separated
    /// (`storage_furniture+flap,kettle+lift`); default: all.
    #[arg(long, value_delimiter = ',', value_name = "PREFIXES")]
    variants: Vec<String>,
}

/// Bounds of the dataset options: (lowest, highest).
const POINTS: (usize, usize) = (64, 16_384);
const SAMPLES_PER_INSTANCE: (usize, usize) = (1, 10_000);
const MAX_THREADS: usize = 256;
const MAX_VARIANT_INSTANCES: usize = 1_000;

impl DatasetCmd {
    /// Check every option before any work starts, naming the option and its bounds.
    fn validate(&self) -> Result<()> {
        let within = |flag: &str, v: usize, (lo, hi): (usize, usize)| -> Result<()> {
            anyhow::ensure!(
                (lo..=hi).contains(&v),
                "{flag} {v}: must be within {lo} … {hi}"
            );
            Ok(())
        };
        within("--points", self.points, POINTS)?;
        within(
            "--samples-per-instance",
            self.samples_per_instance,
            SAMPLES_PER_INSTANCE,
        )?;
        within("--threads", self.threads, (0, MAX_THREADS))?;
        within(
            "--variant-instances",
            self.variant_instances,
            (0, MAX_VARIANT_INSTANCES),
        )?;
        within("--min-part-points", self.min_part_points, (0, self.points))?;
        if let Some(n) = self.limit_instances {
            within("--limit-instances", n, (1, usize::MAX))?;
        }
        anyhow::ensure!(
            (0.0..=1.0).contains(&self.hold_probability),
            "--hold-probability {}: must be a probability within 0 … 1",
            self.hold_probability
        );
        Ok(())
    }

    /// Run the command.
    pub fn run(self) -> Result<()> {
        let mut splits = Vec::new();
        for s in &self.splits {
            let split = DatasetSplit::from_name(s.trim())
                .with_context(|| format!("--splits: unknown split '{s}' (train, val, test)"))?;
            if !splits.contains(&split) {
                splits.push(split);
            }
        }
        self.validate()?;
        let settings = GeneratorSettings {
            samples_per_instance: self.samples_per_instance,
            num_points: self.points,
            seed: self.seed,
            splits,
            limit_instances: self.limit_instances,
            threads: self.threads,
            min_part_points: self.min_part_points,
            hold_probability: self.hold_probability,
            variant_instances: self.variant_instances,
            variants: self.variants.iter().map(|v| v.trim().to_string()).collect(),
            ..GeneratorSettings::default()
        };
        let table = flowbot_twin::dataset::instance_table_of(
            settings.variant_instances,
            &settings.variants,
        );
        let planned = flowbot_twin::dataset::plan(&settings, &table).len();
        let bar = ProgressBar::new((planned * settings.samples_per_instance) as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} samples, {per_sec}, {elapsed} elapsed, eta {eta}",
            )
            .context("progress bar template")?,
        );
        let report = generate(&self.out, &settings, &|n| bar.inc(n))
            .with_context(|| format!("generating the dataset in {}", self.out.display()))?;
        bar.finish();

        outln!(
            "{:<6} {:<18} {:>9} {:>8} {:>13} {:>7} {:>6} {:>12}",
            "split",
            "category",
            "instances",
            "samples",
            "skipped (<pts)",
            "failed",
            "held",
            "hold failed"
        )?;
        let mut per_split =
            std::collections::BTreeMap::<DatasetSplit, (usize, usize, usize)>::new();
        for ((split, category), (n, s)) in report.by_category() {
            outln!(
                "{:<6} {:<18} {:>9} {:>8} {:>13} {:>7} {:>6} {:>12}",
                split.name(),
                category,
                n,
                s.samples,
                s.skipped_few_points,
                s.failed,
                s.held,
                s.hold_failed
            )?;
            let e = per_split.entry(split).or_default();
            e.0 += s.samples;
            e.1 += s.skipped_few_points;
            e.2 += s.failed;
        }
        for (split, (samples, skipped, failed)) in &per_split {
            outln!(
                "{}: {samples} samples ({skipped} skipped for too few part points, {failed} failed)",
                split.name()
            )?;
        }
        let resumed = report.instances.iter().filter(|o| o.resumed).count();
        let (fresh, work_s) = report.fresh_samples();
        outln!(
            "{} instances ({resumed} kept from an earlier run), {fresh} samples generated in {:.1} s wall ({:.1} samples/s; {:.1} s of worker time), {:.1} MB on disk in {}",
            report.instances.len(),
            report.wall_s,
            fresh as f64 / report.wall_s.max(1e-9),
            work_s,
            report.bytes_on_disk as f64 / 1e6,
            self.out.display()
        )?;
        for split in &settings.splits {
            let samples = per_split.get(split).map_or(0, |e| e.0);
            if samples == 0 {
                bail!(
                    "split {} holds 0 samples (every sample was skipped or failed; check \
                     --min-part-points and --limit-instances)",
                    split.name()
                );
            }
        }
        let failures: Vec<_> = report.failures().collect();
        if !failures.is_empty() {
            for f in &failures {
                eprintln!(
                    "{}: {}",
                    f.instance.id,
                    f.error.as_deref().unwrap_or_default()
                );
            }
            bail!("{} instances failed (listed above)", failures.len());
        }
        Ok(())
    }
}
