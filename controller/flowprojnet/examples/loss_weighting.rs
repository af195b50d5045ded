//! Compares point weightings of the regression loss on synthetic cabinets: trains the same
//! network from the same seed with each and prints masked-point metrics on held-out clouds.
//!
//! `cargo run --release -p flowbot-flowprojnet --features train --example loss_weighting -- [STEPS]`

use burn::optim::AdamConfig;
use burn::tensor::Device;
use flowbot_controller::articulation::InferenceConfig;
use flowbot_flowprojnet::LabelledCloud;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::inference::predict_batch;
use flowbot_flowprojnet::input::CloudInput;
use flowbot_flowprojnet::loss::{LossConfig, PointWeighting, balanced_projection_weight};
use flowbot_flowprojnet::metrics::{sample_metrics, summarise};
use flowbot_flowprojnet::model::FlowProjNet;
use flowbot_flowprojnet::synthetic::cabinet;
use flowbot_flowprojnet::trainer::Trainer;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let mut cfg = ModelConfig::default();
    cfg.num_points = 600;
    let batch = 8;
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let train: Vec<LabelledCloud> = (0..256)
        .map(|i| cabinet(&mut rng, cfg.num_points, i % 2 == 1))
        .collect();
    let test: Vec<LabelledCloud> = (0..64)
        .map(|i| cabinet(&mut rng, cfg.num_points, i % 2 == 1))
        .collect();
    let wp = balanced_projection_weight(&train);
    println!("balanced projection weight: {wp:.3} 1/m²; {steps} steps of {batch}");
    let settings = [
        (
            "part-normalised, beta 0.1",
            PointWeighting::PartNormalised,
            0.1,
        ),
        (
            "part-normalised, beta 0 (masked only)",
            PointWeighting::PartNormalised,
            0.0,
        ),
        (
            "uniform over all points (plain MSE)",
            PointWeighting::Uniform,
            0.0,
        ),
    ];
    for (name, weighting, beta) in settings {
        let device = Device::flex();
        device.seed(5);
        let model = FlowProjNet::new(&cfg, &device).expect("config");
        let loss = LossConfig {
            weighting,
            projection_weight: wp,
            off_part_weight: beta,
            class_weight: 0.1,
        };
        let mut t = Trainer::new(
            model,
            cfg.clone(),
            loss,
            &AdamConfig::new().with_epsilon(1e-8),
        );
        let start = std::time::Instant::now();
        for s in 0..steps {
            let refs: Vec<&LabelledCloud> = (0..batch)
                .map(|k| &train[(s * batch + k) % train.len()])
                .collect();
            let lr = 1e-3 * 0.5 * (1.0 + (std::f64::consts::PI * s as f64 / steps as f64).cos());
            t.step(&refs, lr.max(5e-5)).expect("step");
        }
        let model = t.valid_model();
        let inputs: Vec<CloudInput> = test.iter().map(|c| c.input.clone()).collect();
        let preds = predict_batch(&model, &cfg, &inputs, &Device::flex()).expect("predict");
        let m: Vec<_> = test
            .iter()
            .zip(&preds)
            .map(|(c, p)| sample_metrics(c, p, &InferenceConfig::default()))
            .collect();
        let off: f64 = test
            .iter()
            .zip(&preds)
            .map(|(c, p)| {
                let idx: Vec<usize> = (0..c.input.num_valid)
                    .filter(|&i| !c.input.mask[i])
                    .collect();
                idx.iter()
                    .map(|&i| {
                        p.flow[i]
                            .iter()
                            .map(|x| (*x as f64).powi(2))
                            .sum::<f64>()
                            .sqrt()
                    })
                    .sum::<f64>()
                    / idx.len().max(1) as f64
            })
            .sum::<f64>()
            / test.len() as f64;
        let s = summarise(&m);
        println!(
            "{name}: flow cos {:.3}, flow RMSE {:.3}, proj err {:.3} m, axis err median {:.1} deg, origin err median {:.3} m, class acc {:.2}, off-part mean |flow| {:.3} ({:.0} s)",
            s.flow_cosine,
            s.flow_rmse,
            s.projection_error_m,
            s.axis_error_deg_median,
            s.origin_error_m_median,
            s.class_accuracy,
            off,
            start.elapsed().as_secs_f64()
        );
    }
}
