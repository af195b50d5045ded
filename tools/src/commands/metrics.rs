//! `flowbot metrics`: FlowProjNet accuracy per category on a dataset split.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use flowbot_controller::runtime::ControllerConfig;
use flowbot_flowprojnet::LabelledCloud;
use flowbot_flowprojnet::burn::tensor::Device;
use flowbot_flowprojnet::inference::CloudPrediction;
use flowbot_flowprojnet::input::CloudInput;
use flowbot_flowprojnet::metrics::{
    MetricsSummary, SampleMetrics, markdown_table, sample_metrics, summarise,
};
use flowbot_flowprojnet::model_ensemble::mean_prediction;
use flowbot_flowprojnet::plain::PlainFlowProjNet;
use flowbot_flowprojnet::view_ensemble::{predict_view_ensemble, validate_rolls};
use flowbot_flowprojnet::weights;
use flowbot_tools::outln;
use flowbot_tools::output::{prepare_folder, write_atomic};
use rayon::prelude::*;

use crate::training::data;

/// The most clouds in one forward pass of `metrics`.
const MAX_BATCH: usize = 1024;

/// Evaluate FlowProjNet weights on a split.
#[derive(Debug, Args)]
pub struct MetricsCmd {
    /// Dataset folder (with index.json).
    #[arg(long, value_name = "DIR")]
    data: PathBuf,
    /// Weights file (flowprojnet.safetensors).
    #[arg(long, value_name = "FILE")]
    weights: PathBuf,
    /// Further weights (comma separated) whose predictions are averaged with those of
    /// `--weights`, as `eval --ensemble-weights` does.
    #[arg(long, value_delimiter = ',', value_name = "FILE")]
    ensemble_weights: Vec<PathBuf>,
    /// Split: val (novel instances of the training categories) or test (held-out categories).
    #[arg(long, default_value = "val", value_parser = ["train", "val", "test"])]
    split: String,
    /// Clouds per forward pass.
    #[arg(long, default_value_t = 16)]
    batch: usize,
    /// Output folder for metrics_<split>.{json,md} (default: the weights' folder).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Weight of the flow's twist axis in the revolute axis (`inference.twist_axis_weight`;
    /// default: the controller's).
    #[arg(long)]
    twist_axis_weight: Option<f64>,
    /// Rotational share above which a part classified prismatic counts as revolute
    /// (`inference.prismatic_max_rotational_fraction`; default: the controller's; 1 turns the
    /// check off).
    #[arg(long)]
    prismatic_max_rotational_fraction: Option<f64>,
    /// Average each prediction over the cloud rolled about its camera's line of sight by these
    /// angles (comma separated) [deg], as `eval --view-rolls-deg` does; 0 alone is one plain
    /// prediction.
    #[arg(long, value_delimiter = ',', default_value = "0")]
    view_rolls_deg: Vec<f32>,
    /// Also write one CSV row per sample: category, instance, true type, flow and projection
    /// errors, axis and origin errors, classifier and checked type correct, rotational share,
    /// the estimate's inlier fraction, the joint's opening, and the predicted projection's mean
    /// length over the part's RMS radius.
    #[arg(long, value_name = "FILE")]
    samples_csv: Option<PathBuf>,
    /// Only the clouds whose target joint is opened by at most this fraction of its range (0
    /// closed … 1 open): `0.1` measures the views an episode starts from. Writes
    /// metrics_<split>_closed.{json,md} instead of metrics_<split>.{json,md}.
    #[arg(long, value_name = "F")]
    max_joint_fraction: Option<f64>,
    /// Controller configuration (TOML, as `eval --controller-config`) whose `inference` section
    /// the articulation inference uses (default: the controller's); `--twist-axis-weight` and
    /// `--prismatic-max-rotational-fraction` override its fields.
    #[arg(long, value_name = "FILE")]
    controller_config: Option<PathBuf>,
}

impl MetricsCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        if let Some(f) = self.max_joint_fraction
            && !(0.0..=1.0).contains(&f)
        {
            anyhow::bail!("option --max-joint-fraction: {f} is not within [0, 1]");
        }
        anyhow::ensure!(
            (1..=MAX_BATCH).contains(&self.batch),
            "--batch {}: must be within 1 … {MAX_BATCH} clouds",
            self.batch
        );
        let device = Device::flex();
        let (burn_model, cfg) = weights::load(&self.weights, &device)?;
        let model = PlainFlowProjNet::from_model(&burn_model, &cfg)
            .with_context(|| format!("weights {}", self.weights.display()))?;
        let index = data::index(&self.data)?;
        if index.num_points != cfg.num_points {
            anyhow::bail!(
                "dataset has {} points per sample, the weights {} were trained on {}",
                index.num_points,
                self.weights.display(),
                cfg.num_points
            );
        }
        let mut members = Vec::new();
        for f in &self.ensemble_weights {
            let (m, c) = weights::load(f, &device)?;
            if c.num_points != cfg.num_points {
                anyhow::bail!(
                    "option --ensemble-weights: {} takes {} points per cloud, {} takes {}",
                    f.display(),
                    c.num_points,
                    self.weights.display(),
                    cfg.num_points
                );
            }
            members.push(
                PlainFlowProjNet::from_model(&m, &c)
                    .with_context(|| format!("weights {}", f.display()))?,
            );
        }
        let mut split = data::load_split(&self.data, &index, &self.split)?;
        if let Some(f) = self.max_joint_fraction {
            split.keep_fraction_at_most(f as f32);
        }
        if split.clouds.is_empty() {
            anyhow::bail!(
                "split {} of {} has no clouds{}",
                self.split,
                self.data.display(),
                self.max_joint_fraction
                    .map_or(String::new(), |f| format!(" opened by at most {f}"))
            );
        }
        let mut inference = match &self.controller_config {
            Some(p) => super::episode_args::read_controller_config(p)?.inference,
            None => ControllerConfig::default().inference,
        };
        if let Some(w) = self.twist_axis_weight {
            inference.twist_axis_weight = w;
        }
        if let Some(f) = self.prismatic_max_rotational_fraction {
            inference.prismatic_max_rotational_fraction = f;
        }
        if let Err((field, value, reason)) = inference.validate() {
            anyhow::bail!("bad option for {field}: {value} {reason}");
        }
        let rolls: Vec<f32> = self.view_rolls_deg.iter().map(|d| d.to_radians()).collect();
        validate_rolls(&rolls).context("option --view-rolls-deg")?;
        let plain = rolls == [0.0];
        let mut per_sample: Vec<SampleMetrics> = Vec::with_capacity(split.clouds.len());
        let predict = |net: &PlainFlowProjNet, chunk: &[LabelledCloud]| {
            if plain {
                let inputs: Vec<CloudInput> = chunk.iter().map(|c| c.input.clone()).collect();
                net.predict_batch(&inputs)
            } else {
                chunk
                    .iter()
                    .map(|c| predict_view_ensemble(net, &c.input, c.camera_m, &rolls))
                    .collect::<Result<Vec<_>, _>>()
            }
        };
        for chunk in split.clouds.chunks(self.batch.max(1)) {
            let mut preds = predict(&model, chunk)?;
            if !members.is_empty() {
                let all = std::iter::once(Ok(preds))
                    .chain(members.iter().map(|m| predict(m, chunk)))
                    .collect::<Result<Vec<_>, _>>()?;
                preds = (0..chunk.len())
                    .map(|i| {
                        let one: Vec<CloudPrediction> = all.iter().map(|p| p[i].clone()).collect();
                        mean_prediction(&one).context("ensemble members disagree in cloud size")
                    })
                    .collect::<Result<Vec<_>>>()?;
            }
            let m: Vec<SampleMetrics> = chunk
                .par_iter()
                .zip(preds.par_iter())
                .map(|(c, p)| sample_metrics(c, p, &inference))
                .collect();
            per_sample.extend(m);
        }
        let mut by_cat: BTreeMap<String, Vec<SampleMetrics>> = BTreeMap::new();
        for (m, &inst) in per_sample.iter().zip(&split.instances) {
            by_cat
                .entry(data::category(&index, inst).to_string())
                .or_default()
                .push(*m);
        }
        let mut rows: Vec<(String, MetricsSummary)> = by_cat
            .iter()
            .map(|(k, v)| (k.clone(), summarise(v)))
            .collect();
        for (name, revolute) in [("(revolute)", true), ("(prismatic)", false)] {
            let v: Vec<SampleMetrics> = per_sample
                .iter()
                .filter(|m| m.revolute == revolute)
                .copied()
                .collect();
            if !v.is_empty() {
                rows.push((name.to_string(), summarise(&v)));
            }
        }
        rows.push(("all".to_string(), summarise(&per_sample)));
        if let Some(path) = &self.samples_csv {
            write_samples_csv(
                path,
                &index,
                &split.instances,
                &split.joint_fractions,
                &per_sample,
            )?;
        }
        let table = markdown_table(&rows);
        outln!("{table}")?;
        let out = self.out.clone().unwrap_or_else(|| {
            self.weights
                .parent()
                .map(|p| p.to_path_buf())
                .unwrap_or_default()
        });
        prepare_folder(&out)?;
        let json = serde_json::json!({
            "split": self.split,
            "data": self.data.display().to_string(),
            "weights": self.weights.display().to_string(),
            "inference": serde_json::to_value(inference)?,
            "view_rolls_deg": self.view_rolls_deg,
            "ensemble_weights": self.ensemble_weights,
            "max_joint_fraction": self.max_joint_fraction,
            "clouds": split.clouds.len(),
            "categories": rows.iter().map(|(k, v)| (k.clone(), serde_json::to_value(v).unwrap_or_default())).collect::<serde_json::Map<_, _>>(),
        });
        let stem = match self.max_joint_fraction {
            None => format!("metrics_{}", self.split),
            Some(_) => format!("metrics_{}_closed", self.split),
        };
        let jp = out.join(format!("{stem}.json"));
        write_atomic(&jp, &serde_json::to_vec_pretty(&json)?)?;
        let mp = out.join(format!("{stem}.md"));
        write_atomic(&mp, table.as_bytes())?;
        eprintln!("wrote {} and {}", jp.display(), mp.display());
        Ok(())
    }
}

/// One row per sample, in split order.
fn write_samples_csv(
    path: &std::path::Path,
    index: &flowbot_flowprojnet::dataset::DatasetIndex,
    instances: &[u32],
    joint_fractions: &[f32],
    samples: &[SampleMetrics],
) -> Result<()> {
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.5}"));
    let mut text = String::from(
        "category,instance,revolute,flow_cosine,flow_rmse,projection_error_m,axis_error_deg,origin_error_m,class_correct,type_correct,rotational_fraction,inlier_fraction,joint_fraction,projection_ratio\n",
    );
    for ((m, &inst), fraction) in samples.iter().zip(instances).zip(joint_fractions) {
        text.push_str(&format!(
            "{},{},{},{:.5},{:.5},{:.5},{},{},{},{},{:.5},{:.4},{:.4},{:.4}\n",
            data::category(index, inst),
            index
                .instances
                .get(inst as usize)
                .map_or("unknown", |i| i.id.as_str()),
            m.revolute,
            m.flow_cosine,
            m.flow_rmse,
            m.projection_error_m,
            opt(m.axis_error_deg),
            opt(m.origin_error_m),
            m.class_correct,
            m.type_correct,
            m.rotational_fraction,
            m.inlier_fraction,
            fraction,
            m.projection_ratio,
        ));
    }
    Ok(write_atomic(path, text.as_bytes())?)
}
