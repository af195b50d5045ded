//! Checkpoints: the model (with parameter ids), the Adam state (burnpack) and the loop position.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use flowbot_flowprojnet::trainer::Trainer;
use flowbot_flowprojnet::weights;
use serde::{Deserialize, Serialize};

use super::record::EpochRecord;

/// Where the loop stands.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LoopState {
    /// Epoch in progress (or the next one when `batch_in_epoch` is 0).
    pub epoch: usize,
    /// Batches of `epoch` already done.
    pub batch_in_epoch: usize,
    /// Optimiser steps so far.
    pub step: usize,
    /// Records of finished epochs.
    pub epochs: Vec<EpochRecord>,
    /// Training wall time before this run [s].
    pub wall_s: f64,
}

/// Paths of a checkpoint folder.
pub struct Paths {
    /// Model weights.
    pub model: PathBuf,
    /// Optimiser state.
    pub optimizer: PathBuf,
    /// Loop state.
    pub state: PathBuf,
}

/// Checkpoint paths under `out/checkpoint/`.
pub fn paths(out: &Path) -> Paths {
    let dir = out.join("checkpoint");
    Paths {
        model: dir.join("model.safetensors"),
        optimizer: dir.join("optimizer.bpk"),
        state: dir.join("state.json"),
    }
}

/// Write a checkpoint (state last, so a complete state file means a complete checkpoint).
pub fn save(out: &Path, trainer: &Trainer, state: &LoopState) -> Result<()> {
    let p = paths(out);
    weights::save(&p.model, &trainer.valid_model(), &trainer.cfg, true)?;
    trainer
        .optim
        .save(&p.optimizer)
        .map_err(|e| anyhow::anyhow!("optimizer state {}: {e:?}", p.optimizer.display()))?;
    let tmp = p.state.with_extension("json.tmp");
    std::fs::write(&tmp, serde_json::to_vec_pretty(state)?)
        .with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, &p.state).with_context(|| format!("writing {}", p.state.display()))?;
    Ok(())
}

/// Restore a checkpoint into `trainer`; None when there is none.
pub fn load(out: &Path, trainer: &mut Trainer) -> Result<Option<LoopState>> {
    let p = paths(out);
    if !p.state.exists() {
        return Ok(None);
    }
    let state: LoopState = serde_json::from_slice(
        &std::fs::read(&p.state).with_context(|| format!("reading {}", p.state.display()))?,
    )
    .with_context(|| format!("parsing {}", p.state.display()))?;
    trainer.model = weights::load_into_model(&p.model, trainer.model.clone())?;
    let optim = std::mem::replace(
        &mut trainer.optim,
        flowbot_flowprojnet::burn::optim::AdamConfig::new().init(),
    );
    trainer.optim = optim
        .load(&p.optimizer)
        .map_err(|e| anyhow::anyhow!("optimizer state {}: {e:?}", p.optimizer.display()))?;
    Ok(Some(state))
}
