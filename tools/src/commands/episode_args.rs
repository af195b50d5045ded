//! Options shared by `run` and `eval`.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result};
use clap::Args;
use flowbot_controller::runtime::{ControllerConfig, Policy};
use flowbot_flowprojnet::{FlowProjNetPerception, SharedFlowProjNet};
use flowbot_tools::settings_digest::short_hash;
use flowbot_twin::episode::EpisodeConfig;

/// The longest perception latency an episode takes [s].
const MAX_LATENCY_S: f64 = 10.0;
/// The largest noisy-oracle angular noise [deg].
const MAX_NOISE_DEG: f64 = 180.0;
/// The largest view roll either way [deg].
const MAX_VIEW_ROLL_DEG: f32 = 180.0;

/// Parse a policy name.
pub fn parse_policy(s: &str) -> Result<Policy, String> {
    Policy::ALL
        .iter()
        .copied()
        .find(|p| p.name() == s)
        .ok_or_else(|| {
            format!(
                "unknown policy '{s}'; expected one of {}",
                Policy::ALL.map(|p| p.name()).join(", ")
            )
        })
}

/// Which perception drives the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PerceptionChoice {
    /// FlowProjNet and its classifier (the shipped weights, or `--weights`).
    Learned,
    /// The twin's ground-truth flow, projection and type (optionally degraded).
    Oracle,
}

impl PerceptionChoice {
    /// Name in tables and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PerceptionChoice::Learned => "learned",
            PerceptionChoice::Oracle => "oracle",
        }
    }
}

/// Parse a perception name.
pub fn parse_perception(s: &str) -> Result<PerceptionChoice, String> {
    match s {
        "learned" => Ok(PerceptionChoice::Learned),
        "oracle" => Ok(PerceptionChoice::Oracle),
        _ => Err(format!(
            "unknown perception '{s}'; expected learned or oracle"
        )),
    }
}

/// Controller and episode options.
#[derive(Debug, Clone, Args)]
pub struct EpisodeArgs {
    /// Controller configuration (TOML, fields of `ControllerConfig`); flags below override it.
    #[arg(long, value_name = "FILE")]
    pub controller_config: Option<PathBuf>,
    /// MPC horizon H (steps executed between re-observations).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Revolute step size φ_g/K [deg].
    #[arg(long)]
    pub revolute_step_deg: Option<f64>,
    /// Prismatic step size l_g/K [m].
    #[arg(long)]
    pub prismatic_step_m: Option<f64>,
    /// Perception latency in simulated time [s].
    #[arg(long, default_value_t = 0.1)]
    pub latency_s: f64,
    /// Noisy oracle: angular noise on f and r (standard deviation) [deg].
    #[arg(long, default_value_t = 0.0)]
    pub noise_deg: f64,
    /// Noisy oracle: fraction of masked points with wrong-part predictions.
    #[arg(long, default_value_t = 0.0)]
    pub wrong_part: f64,
    /// FlowProjNet weights (safetensors, from `train`) instead of the ones that ship with the
    /// project.
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,
    /// Learned perception: further FlowProjNet weights (comma separated) whose predictions are
    /// averaged with those of the main weights (a model ensemble; one forward pass each).
    #[arg(long, value_delimiter = ',', value_name = "FILE")]
    pub ensemble_weights: Vec<PathBuf>,
    /// Learned perception: average each prediction over the cloud rolled about the line of sight
    /// by these angles (comma separated) [deg]; 0 alone is one plain prediction.
    #[arg(long, value_delimiter = ',', default_value = "0")]
    pub view_rolls_deg: Vec<f32>,
}

impl EpisodeArgs {
    /// What the learned perception is made of, for the settings digest: the SHA-256 of the
    /// weights (the shipped ones, or `--weights`), of each ensemble member, and the view rolls.
    pub fn weights_settings(&self) -> Result<serde_json::Value> {
        let hash_file = |f: &PathBuf| -> Result<String> {
            let bytes = std::fs::read(f).with_context(|| format!("reading {}", f.display()))?;
            Ok(short_hash(&bytes))
        };
        let main = match &self.weights {
            Some(f) => hash_file(f)?,
            None => short_hash(flowbot_flowprojnet::weights::EMBEDDED),
        };
        let members = self
            .ensemble_weights
            .iter()
            .map(hash_file)
            .collect::<Result<Vec<_>>>()?;
        Ok(serde_json::json!({
            "weights": main,
            "ensemble_weights": members,
            "view_rolls_deg": self.view_rolls_deg,
        }))
    }

    /// The learned perception: `--weights`, or the shipped weights.
    pub fn learned(&self) -> Result<SharedFlowProjNet> {
        for d in &self.view_rolls_deg {
            anyhow::ensure!(
                d.is_finite() && d.abs() <= MAX_VIEW_ROLL_DEG,
                "--view-rolls-deg {d}: each roll must be within -{MAX_VIEW_ROLL_DEG} … {MAX_VIEW_ROLL_DEG}°"
            );
        }
        let mut p = match &self.weights {
            Some(f) => FlowProjNetPerception::load(f)?,
            None => FlowProjNetPerception::embedded()?,
        };
        for f in &self.ensemble_weights {
            let member = FlowProjNetPerception::load(f)?;
            p = p
                .with_member(member)
                .with_context(|| format!("option --ensemble-weights: {}", f.display()))?;
        }
        let rolls: Vec<f32> = self.view_rolls_deg.iter().map(|d| d.to_radians()).collect();
        let p = p
            .with_view_rolls(&rolls)
            .context("option --view-rolls-deg")?;
        Ok(SharedFlowProjNet(Arc::new(p)))
    }

    /// The controller configuration for `policy`.
    pub fn controller(&self, policy: Policy) -> Result<ControllerConfig> {
        let mut c = match &self.controller_config {
            Some(p) => read_controller_config(p)?,
            None => ControllerConfig::default(),
        };
        c.policy = policy;
        if let Some(h) = self.horizon {
            c.horizon_steps = h;
        }
        if let Some(d) = self.revolute_step_deg {
            c.revolute_step_rad = d.to_radians();
        }
        if let Some(m) = self.prismatic_step_m {
            c.prismatic_step_m = m;
        }
        c.validate().context("controller configuration")?;
        Ok(c)
    }

    /// The episode configuration for `seed`.
    pub fn episode(&self, seed: u64, keep_trace: bool) -> Result<EpisodeConfig> {
        anyhow::ensure!(
            self.latency_s.is_finite() && (0.0..=MAX_LATENCY_S).contains(&self.latency_s),
            "--latency-s {}: must be a finite time within 0 … {MAX_LATENCY_S} s",
            self.latency_s
        );
        anyhow::ensure!(
            self.noise_deg.is_finite() && (0.0..=MAX_NOISE_DEG).contains(&self.noise_deg),
            "--noise-deg {}: must be a finite angle within 0 … {MAX_NOISE_DEG}°",
            self.noise_deg
        );
        anyhow::ensure!(
            (0.0..=1.0).contains(&self.wrong_part),
            "--wrong-part {}: must be within 0 … 1",
            self.wrong_part
        );
        let mut e = EpisodeConfig {
            perception_latency_s: self.latency_s,
            keep_trace,
            ..Default::default()
        };
        e.oracle_noise.angular_sigma_rad = self.noise_deg.to_radians();
        e.oracle_noise.wrong_part_fraction = self.wrong_part;
        e.oracle_noise.seed = seed;
        Ok(e)
    }
}

/// A controller configuration read from a TOML file (`--controller-config`); the error names
/// the file.
pub fn read_controller_config(path: &std::path::Path) -> Result<ControllerConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str::<ControllerConfig>(&text)
        .with_context(|| format!("controller config {}", path.display()))
}
