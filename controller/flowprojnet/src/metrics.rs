//! Evaluation metrics per sample and their summary: flow cosine similarity and RMSE, projection
//! error, axis direction and origin errors after articulation inference, classifier accuracy, and
//! the type after the flow's rotation check ([`check_type`]).

use flowbot_controller::articulation::{ArticulationType, InferenceConfig, check_type, infer};
use flowbot_controller::flow_twist::fit_flow_twist;
use serde::{Deserialize, Serialize};

use crate::cloud::{LabelledCloud, PRISMATIC};
use crate::inference::CloudPrediction;

/// Metrics of one sample (over its masked real points).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampleMetrics {
    /// Mean cosine similarity of predicted and true flow.
    pub flow_cosine: f64,
    /// sqrt(mean ‖f̂ − f‖²).
    pub flow_rmse: f64,
    /// Mean ‖r̂ − r‖ [m].
    pub projection_error_m: f64,
    /// Unsigned angle between inferred and true axis lines [deg]; None when inference failed.
    pub axis_error_deg: Option<f64>,
    /// Distance from the inferred origin to the true axis line [m] (revolute only).
    pub origin_error_m: Option<f64>,
    /// The classifier's type is the true one.
    pub class_correct: bool,
    /// The type after [`check_type`] (the one articulation inference used) is the true one.
    pub type_correct: bool,
    /// Share of the predicted flow a rigid rotation explains (NaN without a twist fit).
    pub rotational_fraction: f64,
    /// The estimate's inlier fraction: the share of the part's points whose own axis agrees
    /// with the aggregate (NaN when inference failed).
    pub inlier_fraction: f64,
    /// Mean length of the predicted projection over the part's points, as a share of the part's
    /// RMS radius about its centroid: about 1 for a part that turns about an axis at its edge
    /// (the projection reaches across the part), 0 for a sliding one, whose projection label
    /// is zero (NaN with fewer than two part points).
    pub projection_ratio: f64,
    /// True type is revolute.
    pub revolute: bool,
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn to64(v: &[f32; 3]) -> [f64; 3] {
    [v[0] as f64, v[1] as f64, v[2] as f64]
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Metrics of `pred` against `truth` (both of the network's size). The axis is inferred with the
/// true mask and the predicted type after [`check_type`], as the controller does.
pub fn sample_metrics(
    truth: &LabelledCloud,
    pred: &CloudPrediction,
    inference: &InferenceConfig,
) -> SampleMetrics {
    let idx: Vec<usize> = truth.masked_indices().collect();
    let (mut cos, mut cos_n, mut f2, mut r) = (0f64, 0usize, 0f64, 0f64);
    for &i in &idx {
        let (fh, f) = (to64(&pred.flow[i]), to64(&truth.flow[i]));
        let (nh, nt) = (norm(&fh), norm(&f));
        if nh > 1e-9 && nt > 1e-9 {
            cos += dot(&fh, &f) / (nh * nt);
            cos_n += 1;
        } else if nt > 1e-9 {
            cos_n += 1;
        }
        let d = sub(&fh, &f);
        f2 += dot(&d, &d);
        r += norm(&sub(
            &to64(&pred.projection[i]),
            &to64(&truth.projection[i]),
        ));
    }
    let m = idx.len().max(1) as f64;
    let revolute = truth.joint_type != PRISMATIC;
    let points: Vec<[f64; 3]> = truth.input.points.iter().map(to64).collect();
    let flow: Vec<[f64; 3]> = pred.flow.iter().map(to64).collect();
    let proj: Vec<[f64; 3]> = pred.projection.iter().map(to64).collect();
    let valid = truth.input.num_valid.min(points.len());
    let mask: Vec<bool> = (0..points.len())
        .map(|i| i < valid && truth.input.mask[i])
        .collect();
    let classified = if pred.is_prismatic() {
        ArticulationType::Prismatic
    } else {
        ArticulationType::Revolute
    };
    let kind = check_type(&points, &flow, &mask, classified, inference);
    let rotational_fraction =
        fit_flow_twist(&points, &flow, &mask).map_or(f64::NAN, |t| t.rotational_fraction);
    let projection_ratio = {
        let part: Vec<usize> = (0..points.len()).filter(|&i| mask[i]).collect();
        let n = part.len() as f64;
        let mut centroid = [0.0; 3];
        for &i in &part {
            for k in 0..3 {
                centroid[k] += points[i][k] / n;
            }
        }
        let rms_radius_m = (part
            .iter()
            .map(|&i| dot(&sub(&points[i], &centroid), &sub(&points[i], &centroid)))
            .sum::<f64>()
            / n)
            .sqrt();
        let mean_projection_m = part.iter().map(|&i| norm(&proj[i])).sum::<f64>() / n;
        if part.len() >= 2 && rms_radius_m > 1e-9 {
            mean_projection_m / rms_radius_m
        } else {
            f64::NAN
        }
    };
    let axis_true = to64(&truth.axis);
    let axis_true_n = norm(&axis_true).max(1e-12);
    let mut inlier_fraction = f64::NAN;
    let (axis_error_deg, origin_error_m) =
        match infer(&points, &flow, &proj, &mask, kind, inference) {
            Ok(est) => {
                inlier_fraction = est.inlier_fraction;
                let a = [est.axis[0], est.axis[1], est.axis[2]];
                let c = (dot(&a, &axis_true) / (norm(&a).max(1e-12) * axis_true_n))
                    .abs()
                    .min(1.0);
                let origin = if revolute && kind == ArticulationType::Revolute {
                    let o = [est.origin[0], est.origin[1], est.origin[2]];
                    let d = sub(&o, &to64(&truth.origin_m));
                    let w = [
                        axis_true[0] / axis_true_n,
                        axis_true[1] / axis_true_n,
                        axis_true[2] / axis_true_n,
                    ];
                    let along = dot(&d, &w);
                    let perp = [
                        d[0] - along * w[0],
                        d[1] - along * w[1],
                        d[2] - along * w[2],
                    ];
                    Some(norm(&perp))
                } else {
                    None
                };
                (Some(c.acos().to_degrees()), origin)
            }
            Err(_) => (None, None),
        };
    SampleMetrics {
        flow_cosine: if cos_n > 0 { cos / cos_n as f64 } else { 0.0 },
        flow_rmse: (f2 / m).sqrt(),
        projection_error_m: r / m,
        axis_error_deg,
        origin_error_m,
        class_correct: pred.is_prismatic() != revolute,
        type_correct: (kind == ArticulationType::Prismatic) != revolute,
        rotational_fraction,
        inlier_fraction,
        projection_ratio,
        revolute,
    }
}

/// Summary over a set of samples.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MetricsSummary {
    /// Samples.
    pub samples: usize,
    /// Mean flow cosine similarity.
    pub flow_cosine: f64,
    /// Mean per-sample flow RMSE.
    pub flow_rmse: f64,
    /// Mean projection error [m].
    pub projection_error_m: f64,
    /// Mean axis error over samples where inference succeeded [deg].
    pub axis_error_deg_mean: f64,
    /// Median axis error [deg].
    pub axis_error_deg_median: f64,
    /// Mean origin error over revolute samples with an estimate [m].
    pub origin_error_m_mean: f64,
    /// Median origin error [m].
    pub origin_error_m_median: f64,
    /// Samples where articulation inference failed.
    pub inference_failures: usize,
    /// Fraction of correct classifier predictions.
    pub class_accuracy: f64,
    /// Fraction of correct types after the flow's rotation check.
    pub type_accuracy: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    flowbot_controller::articulation::median(&mut v)
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Summarise `samples`.
pub fn summarise(samples: &[SampleMetrics]) -> MetricsSummary {
    let n = samples.len();
    if n == 0 {
        return MetricsSummary::default();
    }
    let axis: Vec<f64> = samples.iter().filter_map(|s| s.axis_error_deg).collect();
    let origin: Vec<f64> = samples.iter().filter_map(|s| s.origin_error_m).collect();
    let col = |f: fn(&SampleMetrics) -> f64| mean(&samples.iter().map(f).collect::<Vec<_>>());
    MetricsSummary {
        samples: n,
        flow_cosine: col(|s| s.flow_cosine),
        flow_rmse: col(|s| s.flow_rmse),
        projection_error_m: col(|s| s.projection_error_m),
        axis_error_deg_mean: mean(&axis),
        axis_error_deg_median: median(axis.clone()),
        origin_error_m_mean: mean(&origin),
        origin_error_m_median: median(origin),
        inference_failures: n - axis.len(),
        class_accuracy: samples.iter().filter(|s| s.class_correct).count() as f64 / n as f64,
        type_accuracy: samples.iter().filter(|s| s.type_correct).count() as f64 / n as f64,
    }
}

/// Markdown table, one row per `(name, summary)`.
pub fn markdown_table(rows: &[(String, MetricsSummary)]) -> String {
    let mut s = String::from(
        "| category | samples | flow cos | flow RMSE | proj err [m] | axis err mean/median [deg] | origin err mean/median [m] | infer fails | class acc | type acc |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let num = |v: f64, digits: usize| {
        if v.is_finite() {
            format!("{v:.digits$}")
        } else {
            "–".to_string()
        }
    };
    for (name, m) in rows {
        s.push_str(&format!(
            "| {name} | {} | {} | {} | {} | {} / {} | {} / {} | {} | {} | {} |\n",
            m.samples,
            num(m.flow_cosine, 3),
            num(m.flow_rmse, 3),
            num(m.projection_error_m, 4),
            num(m.axis_error_deg_mean, 2),
            num(m.axis_error_deg_median, 2),
            num(m.origin_error_m_mean, 4),
            num(m.origin_error_m_median, 4),
            m.inference_failures,
            num(m.class_accuracy, 3),
            num(m.type_accuracy, 3)
        ));
    }
    s
}
