//! The JSON record of a training run.

use flowbot_flowprojnet::augment::AugmentConfig;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::loss::{LossConfig, LossValues};
use serde::{Deserialize, Serialize};

use super::data::IndexSummary;

/// One epoch.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EpochRecord {
    /// Epoch number (from 0).
    pub epoch: usize,
    /// Optimiser steps at its end.
    pub step: usize,
    /// Mean training loss terms over its batches.
    pub train: LossValues,
    /// Validation loss terms (None when there is no val split).
    pub val: Option<LossValues>,
    /// Validation classifier accuracy.
    pub val_class_accuracy: Option<f64>,
    /// Learning rate at its last step.
    pub lr: f64,
    /// Training wall time at its end [s].
    pub wall_s: f64,
    /// False when the time budget cut it short.
    pub complete: bool,
}

/// Options of the run as recorded.
#[derive(Debug, Clone, Serialize)]
pub struct OptionsRecord {
    /// Epochs asked for.
    pub epochs: usize,
    /// Clouds per batch.
    pub batch: usize,
    /// Peak learning rate.
    pub lr: f64,
    /// Seed.
    pub seed: u64,
    /// Warm-up steps.
    pub warmup_steps: usize,
    /// Time budget [min].
    pub max_minutes: Option<f64>,
    /// Rayon threads.
    pub threads: usize,
    /// Resumed from a checkpoint.
    pub resumed: bool,
    /// Times each nearly closed training cloud appears in an epoch.
    pub closed_repeat: usize,
    /// Opening up to which a cloud counts as nearly closed [fraction of the range].
    pub closed_max_fraction: f32,
    /// Clouds drawn in one epoch (repeats counted).
    pub epoch_clouds: usize,
}

/// The whole record.
#[derive(Debug, Clone, Serialize)]
pub struct TrainRecord {
    /// Dataset folder.
    pub data: String,
    /// Index summary.
    pub index: IndexSummary,
    /// Network configuration.
    pub model: ModelConfig,
    /// Parameters.
    pub parameters: usize,
    /// Loss weights (projection weight as used).
    pub loss: LossConfig,
    /// Augmentation (None: off).
    pub augment: Option<AugmentConfig>,
    /// Options.
    pub options: OptionsRecord,
    /// Per epoch.
    pub epochs: Vec<EpochRecord>,
    /// Optimiser steps.
    pub steps: usize,
    /// Training wall time, all runs of this output folder [s].
    pub wall_s: f64,
    /// The time budget stopped the run.
    pub stopped_by_budget: bool,
    /// `git rev-parse HEAD`, when available.
    pub git_revision: Option<String>,
    /// Final weights file.
    pub weights: String,
}
