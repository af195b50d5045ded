//! `flowbot train`: train FlowProjNet on a dataset written by `flowbot dataset`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use flowbot_flowprojnet::augment::AugmentConfig;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::loss::PointWeighting;
use flowbot_tools::outln;

use crate::training::{RECORD_FILE, TrainOptions, WEIGHTS_FILE, run};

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
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Start afresh in an OUT that holds an earlier run (weights, record or checkpoint),
    /// overwriting it; without --resume or --force such an OUT is refused.
    #[arg(long)]
    force: bool,
    /// Wall-time budget [min] (> 0, at most a week): stop cleanly, checkpoint and write the
    /// final weights.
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
    /// the shipped weights: 180 with `--view-roll-probability 0.4`).
    #[arg(long, default_value_t = 0.0, value_parser = parse_roll_deg)]
    max_view_roll_deg: f32,
    /// Probability that a training cloud is rolled (with `--max-view-roll-deg`).
    #[arg(long, default_value_t = 1.0, value_parser = parse_probability)]
    view_roll_probability: f32,
    /// Largest upward tilt of a prismatic part's slide [deg] (0: off), uniform in [0, D]: a drawer
    /// pulled towards the camera becomes a lid lifted upwards.
    #[arg(long, default_value_t = 0.0, value_parser = parse_tilt_deg)]
    max_slide_tilt_deg: f32,
    /// Probability that a prismatic training cloud's slide is tilted (with `--max-slide-tilt-deg`).
    #[arg(long, default_value_t = 0.5, value_parser = parse_tilt_probability)]
    slide_tilt_probability: f32,
    /// Largest uniform resize of the scene either way [1] (1: off), log-uniform in [1/S, S],
    /// about the cloud's centre, camera included.
    #[arg(long, default_value_t = 1.0, value_parser = parse_scale)]
    max_scale: f32,
    /// Largest further stretch along the joint axis either way [1] (1: off), log-uniform in
    /// [1/S, S]: taller or shorter doors, deeper or shallower drawers.
    #[arg(long, default_value_t = 1.0, value_parser = parse_axis_stretch)]
    max_axis_stretch: f32,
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
    /// Times each cloud of a nearly closed part (`--closed-max-fraction`) appears in an epoch
    /// (1: once, as every other cloud): the views every episode starts from.
    #[arg(long, default_value_t = 1, value_parser = parse_closed_repeat)]
    closed_repeat: usize,
    /// Opening up to which a cloud counts as nearly closed [fraction of the joint range].
    #[arg(long, default_value_t = 0.1, value_parser = parse_closed_fraction)]
    closed_max_fraction: f32,
}

/// The largest --batch, --threads, --epochs, --warmup-steps and --val-max.
const MAX_BATCH: usize = 1024;
const MAX_THREADS: usize = 256;
const MAX_EPOCHS: usize = 10_000;
const MAX_STEPS: usize = 10_000_000;
/// The longest --max-minutes (a week) [min].
const MAX_MINUTES: f64 = 7.0 * 24.0 * 60.0;

impl TrainCmd {
    /// Check every option before the dataset is read, naming the option.
    fn validate(&self) -> Result<()> {
        let within = |flag: &str, v: usize, lo: usize, hi: usize| -> Result<()> {
            anyhow::ensure!(
                (lo..=hi).contains(&v),
                "{flag} {v}: must be within {lo} … {hi}"
            );
            Ok(())
        };
        within("--epochs", self.epochs, 1, MAX_EPOCHS)?;
        within("--batch", self.batch, 1, MAX_BATCH)?;
        within("--warmup-steps", self.warmup_steps, 0, MAX_STEPS)?;
        within("--val-max", self.val_max, 0, MAX_STEPS)?;
        if let Some(n) = self.threads {
            within("--threads", n, 1, MAX_THREADS)?;
        }
        anyhow::ensure!(
            self.lr.is_finite() && self.lr > 0.0 && self.lr <= 1.0,
            "--lr {}: must be a finite learning rate within (0, 1]",
            self.lr
        );
        if let Some(m) = self.max_minutes {
            anyhow::ensure!(
                m.is_finite() && m > 0.0 && m <= MAX_MINUTES,
                "--max-minutes {m}: must be a finite budget within (0, {MAX_MINUTES}] min"
            );
        }
        for (flag, v) in [
            ("--projection-weight", self.projection_weight.unwrap_or(1.0)),
            ("--off-part-weight", self.off_part_weight),
            ("--class-weight", self.class_weight),
        ] {
            anyhow::ensure!(
                v.is_finite() && (0.0..=1e6).contains(&v),
                "{flag} {v}: must be a finite weight within 0 … 1e6"
            );
        }
        Ok(())
    }

    /// Refuse to start afresh over an earlier run in OUT unless --force (or --resume).
    fn check_out(&self) -> Result<()> {
        if self.resume || self.force {
            return Ok(());
        }
        let earlier: Vec<String> = [WEIGHTS_FILE, RECORD_FILE, "checkpoint"]
            .into_iter()
            .filter(|f| self.out.join(f).exists())
            .map(String::from)
            .collect();
        anyhow::ensure!(
            earlier.is_empty(),
            "--out {} holds an earlier run ({}); --resume continues it, --force overwrites it",
            self.out.display(),
            earlier.join(", ")
        );
        Ok(())
    }

    /// Run the command.
    pub fn run(self) -> Result<()> {
        self.validate()?;
        self.check_out()?;
        let threads = self
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .context("setting up the thread pool")?;
        // Read, then checked field by field: the errors name the file and the field.
        let model = match &self.model_config {
            Some(p) => ModelConfig::from_json_file(p).context("--model-config")?,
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
                max_slide_tilt_rad: self.max_slide_tilt_deg.to_radians(),
                slide_tilt_probability: self.slide_tilt_probability,
                max_scale: self.max_scale,
                max_axis_stretch: self.max_axis_stretch,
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
            closed_repeat: self.closed_repeat,
            closed_max_fraction: self.closed_max_fraction,
            progress: true,
        };
        let record = run(&opts)?;
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "weights": record.weights,
                "steps": record.steps,
                "epochs": record.epochs.len(),
                "wall_s": record.wall_s,
                "stopped_by_budget": record.stopped_by_budget,
                "last_epoch": record.epochs.last(),
            }))?
        )?;
        Ok(())
    }
}

/// `--max-view-roll-deg`: a finite angle in [0, 180].
fn parse_roll_deg(s: &str) -> Result<f32, String> {
    number_in("--max-view-roll-deg", s, 0.0..=180.0)
}

/// A number in `range`, named by its flag in the error.
fn number_in(flag: &str, s: &str, range: std::ops::RangeInclusive<f32>) -> Result<f32, String> {
    let v: f32 = s
        .parse()
        .map_err(|e| format!("{flag}: {s:?} is not a number ({e})"))?;
    if !range.contains(&v) {
        return Err(format!(
            "{flag}: {v} is outside [{}, {}]",
            range.start(),
            range.end()
        ));
    }
    Ok(v)
}

/// `--view-roll-probability`: a probability in [0, 1].
fn parse_probability(s: &str) -> Result<f32, String> {
    number_in("--view-roll-probability", s, 0.0..=1.0)
}

/// `--max-slide-tilt-deg`: an angle in [0, 90].
fn parse_tilt_deg(s: &str) -> Result<f32, String> {
    number_in("--max-slide-tilt-deg", s, 0.0..=90.0)
}

/// `--slide-tilt-probability`: a probability in [0, 1].
fn parse_tilt_probability(s: &str) -> Result<f32, String> {
    number_in("--slide-tilt-probability", s, 0.0..=1.0)
}

/// `--max-scale`: a factor in [1, 2].
fn parse_scale(s: &str) -> Result<f32, String> {
    number_in("--max-scale", s, 1.0..=2.0)
}

/// `--max-axis-stretch`: a factor in [1, 2].
fn parse_axis_stretch(s: &str) -> Result<f32, String> {
    number_in("--max-axis-stretch", s, 1.0..=2.0)
}

/// `--closed-repeat`: a whole number in [1, 10].
fn parse_closed_repeat(s: &str) -> Result<usize, String> {
    let v: usize = s
        .parse()
        .map_err(|e| format!("--closed-repeat: {s:?} is not a whole number ({e})"))?;
    if !(1..=10).contains(&v) {
        return Err(format!("--closed-repeat: {v} is outside [1, 10]"));
    }
    Ok(v)
}

/// `--closed-max-fraction`: a fraction in [0, 1].
fn parse_closed_fraction(s: &str) -> Result<f32, String> {
    number_in("--closed-max-fraction", s, 0.0..=1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn when_an_augmentation_value_is_out_of_range_expect_an_error_naming_the_flag() {
        let e = parse_tilt_deg("120").unwrap_err();
        assert!(
            e.contains("--max-slide-tilt-deg") && e.contains("[0, 90]"),
            "{e}"
        );
        let e = parse_tilt_probability("NaN").unwrap_err();
        assert!(e.contains("--slide-tilt-probability"), "{e}");
        let e = parse_probability("x").unwrap_err();
        assert!(
            e.contains("--view-roll-probability") && e.contains("not a number"),
            "{e}"
        );
        let e = parse_roll_deg("-1").unwrap_err();
        assert!(e.contains("--max-view-roll-deg"), "{e}");
        let e = parse_scale("0.8").unwrap_err();
        assert!(e.contains("--max-scale") && e.contains("[1, 2]"), "{e}");
        let e = parse_axis_stretch("inf").unwrap_err();
        assert!(e.contains("--max-axis-stretch"), "{e}");
        assert_eq!(parse_axis_stretch("1.5"), Ok(1.5));
        assert_eq!(parse_tilt_deg("90"), Ok(90.0));
        assert_eq!(parse_tilt_probability("0.5"), Ok(0.5));
        let e = parse_closed_repeat("0").unwrap_err();
        assert!(
            e.contains("--closed-repeat") && e.contains("[1, 10]"),
            "{e}"
        );
        let e = parse_closed_repeat("2.5").unwrap_err();
        assert!(e.contains("not a whole number"), "{e}");
        let e = parse_closed_fraction("1.5").unwrap_err();
        assert!(e.contains("--closed-max-fraction"), "{e}");
        assert_eq!(parse_closed_repeat("3"), Ok(3));
    }
}
