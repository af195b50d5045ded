//! `flowbot train`: train FlowProjNet on a dataset written by `flowbot dataset`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use flowbot_flowprojnet::augment::AugmentConfig;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::loss::PointWeighting;

use crate::training::{TrainOptions, run};

/// Train FlowProjNet.
#[derive(Debug, Args)]
pub struct TrainCmd {
    /// Dataset folder (with index.json).
    #[arg(long, value_name = "DIR")]
    data: PathBuf,
    /// Output folder: flowprojnet.safetensors, training.json, checkpoint/.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Epochs over the training split.
    #[arg(long, default_value_t = 20)]
    epochs: usize,
    /// Clouds per batch.
    #[arg(long, default_value_t = 16)]
    batch: usize,
    /// Peak learning rate (Adam; linear warm-up, then cosine decay to 5 %).
    #[arg(long, default_value_t = 1e-3)]
    lr: f64,
    /// Warm-up steps.
    #[arg(long, default_value_t = 200)]
    warmup_steps: usize,
    /// Seed of initialisation, shuffling and augmentation.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Continue from OUT/checkpoint/ (model, Adam state, loop position).
    #[arg(long)]
    resume: bool,
    /// Wall-time budget [min]: stop cleanly, checkpoint and write the final weights.
    #[arg(long)]
    max_minutes: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Validation clouds evaluated per epoch.
    #[arg(long, default_value_t = 512)]
    val_max: usize,
    /// Turn off augmentation (rotation about z, optional roll about the line of sight, 2 mm
    /// jitter).
    #[arg(long)]
    no_augment: bool,
    /// Largest roll about the camera's line of sight either way [deg] (0: yaw and jitter only;
    /// the shipped weights: 90 with `--view-roll-probability 0.4`).
    #[arg(long, default_value_t = 0.0, value_parser = parse_roll_deg)]
    max_view_roll_deg: f32,
    /// Probability that a training cloud is rolled (with `--max-view-roll-deg`).
    #[arg(long, default_value_t = 1.0, value_parser = parse_probability)]
    view_roll_probability: f32,
    /// Network configuration (JSON); default: the built-in one.
    #[arg(long, value_name = "FILE")]
    model_config: Option<PathBuf>,
    /// Projection loss weight [1/m²]; default: balanced from the training labels.
    #[arg(long)]
    projection_weight: Option<f32>,
    /// Weight every real point equally (plain MSE) instead of per-cloud part-normalised.
    #[arg(long)]
    uniform_point_weights: bool,
    /// Weight of the off-part points relative to the part points.
    #[arg(long, default_value_t = 0.1)]
    off_part_weight: f32,
    /// Classifier cross-entropy weight.
    #[arg(long, default_value_t = 0.1)]
    class_weight: f32,
}

impl TrainCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        let threads = self
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .context("setting up the thread pool")?;
        let model = match &self.model_config {
            Some(p) => serde_json::from_slice(
                &std::fs::read(p).with_context(|| format!("reading {}", p.display()))?,
            )
            .with_context(|| format!("parsing {}", p.display()))?,
            None => ModelConfig::default(),
        };
        let opts = TrainOptions {
            data: self.data,
            out: self.out,
            epochs: self.epochs,
            batch: self.batch,
            lr: self.lr,
            lr_floor_fraction: 0.05,
            warmup_steps: self.warmup_steps,
            seed: self.seed,
            resume: self.resume,
            max_minutes: self.max_minutes,
            threads,
            val_max: self.val_max,
            augment: (!self.no_augment).then(|| AugmentConfig {
                max_view_roll_rad: self.max_view_roll_deg.to_radians(),
                view_roll_probability: self.view_roll_probability,
                ..AugmentConfig::default()
            }),
            model,
            projection_weight: self.projection_weight,
            weighting: if self.uniform_point_weights {
                PointWeighting::Uniform
            } else {
                PointWeighting::PartNormalised
            },
            off_part_weight: self.off_part_weight,
            class_weight: self.class_weight,
            progress: true,
        };
        let record = run(&opts)?;
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "weights": record.weights,
                "steps": record.steps,
                "epochs": record.epochs.len(),
                "wall_s": record.wall_s,
                "stopped_by_budget": record.stopped_by_budget,
                "last_epoch": record.epochs.last(),
            }))?
        );
        Ok(())
    }
}

/// `--max-view-roll-deg`: a finite angle in [0, 180].
fn parse_roll_deg(s: &str) -> Result<f32, String> {
    let v: f32 = s
        .parse()
        .map_err(|e| format!("--max-view-roll-deg: {s:?} is not a number ({e})"))?;
    if !(0.0..=180.0).contains(&v) {
        return Err(format!("--max-view-roll-deg: {v} is outside [0, 180]"));
    }
    Ok(v)
}

/// `--view-roll-probability`: a probability in [0, 1].
fn parse_probability(s: &str) -> Result<f32, String> {
    let v: f32 = s
        .parse()
        .map_err(|e| format!("--view-roll-probability: {s:?} is not a number ({e})"))?;
    if !(0.0..=1.0).contains(&v) {
        return Err(format!("--view-roll-probability: {v} is outside [0, 1]"));
    }
    Ok(v)
}
