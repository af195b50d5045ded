//! Subcommands.

pub mod bench;
pub mod config;
pub mod dataset;
pub mod episode_args;
pub mod eval;
pub mod metrics;
pub mod objects;
pub mod observe;
pub mod run;
pub mod scene;
pub mod train;

use anyhow::{Context, Result};
use flowbot_twin::SceneConfig;

use crate::SceneArgs;

/// Load the scene configuration named by the arguments (or the embedded default).
pub fn load_config(args: &SceneArgs) -> Result<SceneConfig> {
    let mut cfg = match &args.config {
        Some(p) => SceneConfig::from_toml_file(p)?,
        None => SceneConfig::default(),
    };
    if let Some(id) = &args.instance {
        let inst = SceneConfig::for_instance(id)?;
        cfg.object = inst.object;
        cfg.task.part = inst.task.part;
    }
    if let Some(part) = &args.part {
        cfg.task.part = part.clone();
    }
    cfg.validate().context("scene configuration")?;
    Ok(cfg)
}
