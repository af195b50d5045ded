//! The FlowProjNet training loop: seeded shuffling, augmentation, Adam with a cosine schedule,
//! per-epoch validation and checkpoints, resume, a wall-time budget, final weights and a record.

pub mod checkpoint;
pub mod data;
pub mod record;
pub mod schedule;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use flowbot_flowprojnet::LabelledCloud;
use flowbot_flowprojnet::augment::{AugmentConfig, augment};
use flowbot_flowprojnet::burn::module::Module;
use flowbot_flowprojnet::burn::optim::AdamConfig;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::inference::predict_batch;
use flowbot_flowprojnet::input::CloudInput;
use flowbot_flowprojnet::loss::{
    LossConfig, LossValues, PointWeighting, balanced_projection_weight,
};
use flowbot_flowprojnet::model::FlowProjNet;
use flowbot_flowprojnet::trainer::{Trainer, evaluate};
use flowbot_flowprojnet::weights;
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use checkpoint::LoopState;
use record::{EpochRecord, OptionsRecord, TrainRecord};

/// Name of the final weights file in the output folder.
pub const WEIGHTS_FILE: &str = "flowprojnet.safetensors";
/// Name of the record in the output folder.
pub const RECORD_FILE: &str = "training.json";

/// Everything the loop needs.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// Dataset folder.
    pub data: PathBuf,
    /// Output folder.
    pub out: PathBuf,
    /// Epochs.
    pub epochs: usize,
    /// Clouds per batch.
    pub batch: usize,
    /// Peak learning rate.
    pub lr: f64,
    /// Final learning rate as a fraction of the peak.
    pub lr_floor_fraction: f64,
    /// Linear warm-up [steps].
    pub warmup_steps: usize,
    /// Seed of initialisation, shuffling and augmentation.
    pub seed: u64,
    /// Continue from `out/checkpoint/`.
    pub resume: bool,
    /// Wall-time budget [min].
    pub max_minutes: Option<f64>,
    /// Rayon threads (recorded; the pool is set up by the caller).
    pub threads: usize,
    /// Validation clouds used per epoch (evenly spaced over the split).
    pub val_max: usize,
    /// Augmentation (None: off).
    pub augment: Option<AugmentConfig>,
    /// Network.
    pub model: ModelConfig,
    /// Loss weights; `projection_weight` None: balanced from the training labels.
    pub projection_weight: Option<f32>,
    /// Per-point weighting of the regression loss.
    pub weighting: PointWeighting,
    /// Off-part weight β.
    pub off_part_weight: f32,
    /// Classifier weight λ.
    pub class_weight: f32,
    /// Times each training cloud of a nearly closed part appears in an epoch (1: once, as every
    /// other cloud).
    pub closed_repeat: usize,
    /// Opening (fraction of the joint range) up to which a cloud counts as nearly closed.
    pub closed_max_fraction: f32,
    /// Show a progress bar.
    pub progress: bool,
}

/// HEAD when the run starts, with `-dirty` when tracked files differ from it.
fn git_revision() -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()?;
    let head = out
        .status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())?;
    let dirty = std::process::Command::new("git")
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .is_some_and(|o| o.status.success() && !o.stdout.is_empty());
    Some(if dirty { format!("{head}-dirty") } else { head })
}

fn mean_losses(v: &[LossValues]) -> LossValues {
    let n = v.len().max(1) as f32;
    let mut m = LossValues::default();
    for l in v {
        m.total += l.total / n;
        m.flow += l.flow / n;
        m.projection += l.projection / n;
        m.class += l.class / n;
    }
    m
}

/// Validation loss and classifier accuracy over `clouds` (batches of `batch`).
fn validate(
    model: &FlowProjNet,
    cfg: &ModelConfig,
    loss: &LossConfig,
    clouds: &[&LabelledCloud],
    batch: usize,
) -> Result<(LossValues, f64)> {
    let mut losses = Vec::new();
    let mut correct = 0usize;
    let device = flowbot_flowprojnet::burn::tensor::Device::flex();
    for chunk in clouds.chunks(batch.max(1)) {
        losses.push(evaluate(model, cfg, loss, chunk)?);
        let inputs: Vec<CloudInput> = chunk.iter().map(|c| c.input.clone()).collect();
        let preds = predict_batch(model, cfg, &inputs, &device)?;
        correct += preds
            .iter()
            .zip(chunk)
            .filter(|(p, c)| p.is_prismatic() == (c.joint_type == 1))
            .count();
    }
    Ok((
        mean_losses(&losses),
        correct as f64 / clouds.len().max(1) as f64,
    ))
}

fn evenly_spaced<T>(v: &[T], max: usize) -> Vec<&T> {
    if v.len() <= max {
        return v.iter().collect();
    }
    (0..max).map(|i| &v[i * v.len() / max]).collect()
}

/// How often each training cloud appears in an epoch: `closed_repeat` times for a cloud whose
/// part is opened by at most `closed_max_fraction` of its range (the views every episode starts
/// from), once for the others. `fractions` empty: every cloud once.
fn repeats(
    fractions: &[f32],
    len: usize,
    closed_repeat: usize,
    closed_max_fraction: f32,
) -> Vec<usize> {
    (0..len)
        .map(|i| match fractions.get(i) {
            Some(f) if *f <= closed_max_fraction => closed_repeat.max(1),
            _ => 1,
        })
        .collect()
}

/// The order of epoch `epoch`: every cloud index `repeat[i]` times, shuffled (a pure function
/// of seed, epoch and repeats, so a resumed run sees the same order).
fn epoch_order(repeat: &[usize], seed: u64, epoch: usize) -> Vec<usize> {
    let mut order: Vec<usize> = repeat
        .iter()
        .enumerate()
        .flat_map(|(i, r)| std::iter::repeat_n(i, *r))
        .collect();
    let mut rng =
        ChaCha8Rng::seed_from_u64(seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(epoch as u64 + 1)));
    order.shuffle(&mut rng);
    order
}

/// Train on the clouds given (the dataset-free core of [`run`]); `train_fractions` gives each
/// training cloud's opening (empty: unknown, no cloud counts as nearly closed).
pub fn train_on(
    opts: &TrainOptions,
    train: &[LabelledCloud],
    train_fractions: &[f32],
    val: &[LabelledCloud],
    index: data::IndexSummary,
) -> Result<TrainRecord> {
    let wall = Instant::now();
    // The revision the run starts from (the tree may change while it trains).
    let revision = git_revision();
    if train.is_empty() {
        bail!("no training samples");
    }
    if opts.batch == 0 || opts.epochs == 0 {
        bail!("--batch and --epochs must be positive");
    }
    if opts.closed_repeat == 0 {
        bail!("--closed-repeat must be at least 1 (1: every cloud once)");
    }
    if !(0.0..=1.0).contains(&opts.closed_max_fraction) {
        bail!(
            "--closed-max-fraction must be in [0, 1], got {}",
            opts.closed_max_fraction
        );
    }
    if !train_fractions.is_empty() && train_fractions.len() != train.len() {
        bail!(
            "{} openings for {} training clouds",
            train_fractions.len(),
            train.len()
        );
    }
    let repeat = repeats(
        train_fractions,
        train.len(),
        opts.closed_repeat,
        opts.closed_max_fraction,
    );
    let epoch_len: usize = repeat.iter().sum();
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("creating {}", opts.out.display()))?;
    let cfg = opts.model.clone();
    let loss = LossConfig {
        weighting: opts.weighting,
        projection_weight: opts
            .projection_weight
            .unwrap_or_else(|| balanced_projection_weight(train)),
        off_part_weight: opts.off_part_weight,
        class_weight: opts.class_weight,
    };
    tracing::info!(?loss, "loss weights");
    let init_device = flowbot_flowprojnet::burn::tensor::Device::flex();
    init_device.seed(opts.seed);
    let model = FlowProjNet::new(&cfg, &init_device)?;
    let parameters = model.num_params();
    let mut trainer = Trainer::new(
        model,
        cfg.clone(),
        loss,
        &AdamConfig::new().with_epsilon(1e-8),
    );
    trainer.device.seed(opts.seed);
    let mut state = LoopState {
        epoch: 0,
        batch_in_epoch: 0,
        step: 0,
        epochs: Vec::new(),
        wall_s: 0.0,
    };
    let mut resumed = false;
    if opts.resume {
        match checkpoint::load(&opts.out, &mut trainer)? {
            Some(s) => {
                tracing::info!(epoch = s.epoch, step = s.step, "resuming");
                state = s;
                resumed = true;
            }
            None => tracing::warn!(
                "--resume: no checkpoint in {}, starting fresh",
                opts.out.display()
            ),
        }
    }
    let per_epoch = epoch_len.div_ceil(opts.batch);
    let total = per_epoch * opts.epochs;
    let val_set = evenly_spaced(val, opts.val_max);
    let bar = if opts.progress {
        ProgressBar::new(total as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} steps, eta {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_position(state.step as u64);
    let budget_s = opts.max_minutes.map(|m| m * 60.0);
    let mut stopped_by_budget = false;
    let mut lr = opts.lr;
    while state.epoch < opts.epochs && !stopped_by_budget {
        let epoch = state.epoch;
        let order = epoch_order(&repeat, opts.seed, epoch);
        let mut losses = Vec::new();
        let batches: Vec<&[usize]> = order.chunks(opts.batch).collect();
        let mut b = state.batch_in_epoch;
        while b < batches.len() {
            if budget_s.is_some_and(|s| state.wall_s + wall.elapsed().as_secs_f64() >= s) {
                stopped_by_budget = true;
                break;
            }
            let step = state.step;
            let clouds: Vec<LabelledCloud> = match &opts.augment {
                Some(a) => batches[b]
                    .par_iter()
                    .map(|&i| {
                        let mut rng = ChaCha8Rng::seed_from_u64(
                            opts.seed.wrapping_add(1 + (step * opts.batch + i) as u64),
                        );
                        augment(&train[i], a, &mut rng)
                    })
                    .collect(),
                None => batches[b].iter().map(|&i| train[i].clone()).collect(),
            };
            let refs: Vec<&LabelledCloud> = clouds.iter().collect();
            lr = schedule::cosine_lr(
                step,
                total,
                opts.lr,
                opts.warmup_steps,
                opts.lr_floor_fraction,
            );
            let l = trainer.step(&refs, lr)?;
            if !l.total.is_finite() {
                bail!("loss is not finite at step {step} (epoch {epoch}): {l:?}");
            }
            losses.push(l);
            state.step += 1;
            b += 1;
            state.batch_in_epoch = b;
            bar.set_position(state.step as u64);
            bar.set_message(format!(
                "epoch {epoch} loss {:.4} (flow {:.4} proj {:.4} cls {:.3}) lr {lr:.2e}",
                l.total, l.flow, l.projection, l.class
            ));
        }
        let complete = b >= batches.len();
        let model = trainer.valid_model();
        let (val_loss, val_acc) = if val_set.is_empty() {
            (None, None)
        } else {
            let (l, a) = validate(&model, &cfg, &trainer.loss, &val_set, opts.batch)?;
            (Some(l), Some(a))
        };
        let rec = EpochRecord {
            epoch,
            step: state.step,
            train: mean_losses(&losses),
            val: val_loss,
            val_class_accuracy: val_acc,
            lr,
            wall_s: state.wall_s + wall.elapsed().as_secs_f64(),
            complete,
        };
        tracing::info!(?rec, "epoch done");
        bar.println(format!(
            "epoch {epoch}: train {:.4}{}",
            rec.train.total,
            rec.val
                .map(|v| format!(
                    ", val {:.4} (flow {:.4} proj {:.4}), val class acc {:.3}",
                    v.total,
                    v.flow,
                    v.projection,
                    val_acc.unwrap_or(0.0)
                ))
                .unwrap_or_default()
        ));
        state.epochs.push(rec);
        if complete {
            state.epoch += 1;
            state.batch_in_epoch = 0;
        }
        let mut saved = state.clone();
        saved.wall_s = state.wall_s + wall.elapsed().as_secs_f64();
        checkpoint::save(&opts.out, &trainer, &saved)?;
    }
    bar.finish_and_clear();
    let weights_path = opts.out.join(WEIGHTS_FILE);
    weights::save(&weights_path, &trainer.valid_model(), &cfg, false)?;
    let record = TrainRecord {
        data: opts.data.display().to_string(),
        index,
        model: cfg,
        parameters,
        loss: trainer.loss,
        augment: opts.augment,
        options: OptionsRecord {
            epochs: opts.epochs,
            batch: opts.batch,
            lr: opts.lr,
            seed: opts.seed,
            warmup_steps: opts.warmup_steps,
            max_minutes: opts.max_minutes,
            threads: opts.threads,
            resumed,
            closed_repeat: opts.closed_repeat,
            closed_max_fraction: opts.closed_max_fraction,
            epoch_clouds: epoch_len,
        },
        epochs: state.epochs.clone(),
        steps: state.step,
        wall_s: state.wall_s + wall.elapsed().as_secs_f64(),
        stopped_by_budget,
        git_revision: revision,
        weights: weights_path.display().to_string(),
    };
    let rec_path = opts.out.join(RECORD_FILE);
    flowbot_tools::output::write_atomic(&rec_path, &serde_json::to_vec_pretty(&record)?)?;
    Ok(record)
}

/// Load the dataset at `opts.data` and train.
pub fn run(opts: &TrainOptions) -> Result<TrainRecord> {
    let index = data::index(&opts.data)?;
    let mut opts = opts.clone();
    if index.num_points != opts.model.num_points {
        tracing::info!(
            from = opts.model.num_points,
            to = index.num_points,
            "network point count set to the dataset's"
        );
        opts.model.num_points = index.num_points;
    }
    let train = data::load_split(&opts.data, &index, "train")?;
    let val = data::load_split(&opts.data, &index, "val")?;
    tracing::info!(
        train = train.clouds.len(),
        val = val.clouds.len(),
        "dataset loaded"
    );
    train_on(
        &opts,
        &train.clouds,
        &train.joint_fractions,
        &val.clouds,
        data::summary(&index),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use flowbot_flowprojnet::dataset::{
        DatasetIndex, InstanceInfo, JOINT_PRISMATIC, JOINT_REVOLUTE, Sample, ShardInfo,
        write_index, write_shard,
    };
    use flowbot_flowprojnet::synthetic::cabinet;

    fn sample(c: &LabelledCloud, instance: u32) -> Sample {
        Sample {
            points: c.input.points.clone(),
            mask: c.input.mask.iter().map(|&m| m as u8).collect(),
            flow: c.flow.clone(),
            projection: c.projection.clone(),
            joint_type: c.joint_type,
            axis: c.axis,
            origin: c.origin_m,
            joint_fraction: 0.5,
            instance,
            camera_position: [2.0, 0.0, 1.5],
            num_valid: c.input.num_valid as u32,
        }
    }

    #[test]
    fn when_training_a_few_steps_on_a_tiny_dataset_expect_weights_record_and_resume() {
        let dir = std::env::temp_dir().join(format!("flowbot-train-smoke-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let data = dir.join("data");
        std::fs::create_dir_all(data.join("train")).unwrap();
        std::fs::create_dir_all(data.join("val")).unwrap();
        let n = 48;
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut shards = Vec::new();
        let mut instances = Vec::new();
        for (k, split) in ["train", "val"].iter().enumerate() {
            for j in 0..2u32 {
                let id = (k as u32) * 2 + j;
                let prismatic = j == 1;
                let samples: Vec<Sample> = (0..3)
                    .map(|_| sample(&cabinet(&mut rng, n, prismatic), id))
                    .collect();
                let file = format!("{split}/obj-{id}.safetensors");
                write_shard(&data.join(&file), &samples).unwrap();
                shards.push(ShardInfo {
                    file,
                    split: split.to_string(),
                    samples: samples.len(),
                });
                instances.push(InstanceInfo {
                    id: format!("obj-{id}"),
                    category: if prismatic { "drawer" } else { "door" }.to_string(),
                    split: split.to_string(),
                    joint_type: if prismatic {
                        JOINT_PRISMATIC
                    } else {
                        JOINT_REVOLUTE
                    },
                });
            }
        }
        let index = DatasetIndex {
            version: flowbot_flowprojnet::dataset::FORMAT_VERSION,
            num_points: n,
            seed: 1,
            instances,
            shards,
            generator: serde_json::json!({"synthetic": true}),
        };
        write_index(&data, &index).unwrap();
        let mut opts = TrainOptions {
            data: data.clone(),
            out: dir.join("out"),
            epochs: 2,
            batch: 4,
            lr: 1e-3,
            lr_floor_fraction: 0.05,
            warmup_steps: 1,
            seed: 3,
            resume: false,
            max_minutes: None,
            threads: 1,
            val_max: 8,
            augment: Some(AugmentConfig::default()),
            model: ModelConfig::tiny(1200),
            projection_weight: None,
            weighting: PointWeighting::PartNormalised,
            off_part_weight: 0.1,
            class_weight: 0.1,
            closed_repeat: 1,
            closed_max_fraction: 0.1,
            progress: false,
        };
        let rec = run(&opts).unwrap();
        assert_eq!(rec.model.num_points, n);
        assert_eq!(rec.steps, 4);
        assert_eq!(rec.epochs.len(), 2);
        assert!(
            rec.epochs
                .iter()
                .all(|e| e.val.is_some() && e.train.total.is_finite())
        );
        let w = opts.out.join(WEIGHTS_FILE);
        assert!(w.exists());
        weights::load(&w, &flowbot_flowprojnet::burn::tensor::Device::flex()).unwrap();
        assert!(opts.out.join(RECORD_FILE).exists());
        // Resume with one more epoch: continues at step 4.
        opts.resume = true;
        opts.epochs = 3;
        let rec = run(&opts).unwrap();
        assert!(rec.options.resumed);
        assert_eq!(rec.steps, 6);
        assert_eq!(rec.epochs.len(), 3);
        // A zero budget stops before any step and still writes weights.
        opts.resume = false;
        opts.max_minutes = Some(0.0);
        opts.out = dir.join("out-budget");
        let rec = run(&opts).unwrap();
        assert!(rec.stopped_by_budget);
        assert_eq!(rec.steps, 0);
        assert!(opts.out.join(WEIGHTS_FILE).exists());
        // Nearly closed clouds repeated: every sample of this dataset is half open (0.5), so
        // with the bound at 0.5 each of the 6 appears twice: 12 clouds, 3 batches of 4.
        opts.max_minutes = None;
        opts.epochs = 1;
        opts.closed_repeat = 2;
        opts.closed_max_fraction = 0.5;
        opts.out = dir.join("out-closed");
        let rec = run(&opts).unwrap();
        assert_eq!(rec.steps, 3);
        assert_eq!(rec.options.epoch_clouds, 12);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn when_closed_clouds_are_repeated_expect_each_the_given_times_in_every_epoch_order() {
        let fractions = [0.0, 0.3, 0.05, 0.1, 0.9];
        let r = repeats(&fractions, fractions.len(), 3, 0.1);
        assert_eq!(r, [3, 1, 3, 3, 1]);
        for epoch in 0..3 {
            let order = epoch_order(&r, 7, epoch);
            assert_eq!(order.len(), 11);
            for (i, n) in r.iter().enumerate() {
                assert_eq!(order.iter().filter(|j| **j == i).count(), *n, "cloud {i}");
            }
            // A pure function of seed and epoch.
            assert_eq!(order, epoch_order(&r, 7, epoch));
        }
        assert_ne!(epoch_order(&r, 7, 0), epoch_order(&r, 7, 1));
        // Without openings (or with a repeat of 1) every cloud appears once.
        assert_eq!(repeats(&[], 4, 3, 0.1), [1, 1, 1, 1]);
        assert_eq!(repeats(&fractions, 5, 1, 0.1), [1; 5]);
    }
}
