//! The plain forward pass (`src/plain.rs`) against burn's: the same outputs up to the order of
//! floating-point sums, on the shipped weights and on fresh networks; deterministic; bad clouds
//! refused by position.

use burn::tensor::Device;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::inference::{CloudPrediction, InferenceError, predict_batch};
use flowbot_flowprojnet::input::{CloudInput, InputError};
use flowbot_flowprojnet::model::FlowProjNet;
use flowbot_flowprojnet::plain::PlainFlowProjNet;
use flowbot_flowprojnet::synthetic::cabinet;
use flowbot_flowprojnet::weights;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Largest absolute difference over flow, projection and logits, and the largest magnitude.
fn max_diff(a: &[CloudPrediction], b: &[CloudPrediction]) -> (f32, f32) {
    assert_eq!(a.len(), b.len());
    let (mut diff, mut scale) = (0f32, 0f32);
    for (p, q) in a.iter().zip(b) {
        assert_eq!(p.flow.len(), q.flow.len());
        let pv = p
            .flow
            .iter()
            .chain(&p.projection)
            .flatten()
            .chain(&p.logits);
        let qv = q
            .flow
            .iter()
            .chain(&q.projection)
            .flatten()
            .chain(&q.logits);
        for (x, y) in pv.zip(qv) {
            diff = diff.max((x - y).abs());
            scale = scale.max(x.abs());
        }
    }
    (diff, scale)
}

fn clouds(seed: u64, n: usize, count: usize) -> Vec<CloudInput> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|i| cabinet(&mut rng, n, i % 2 == 1).input)
        .collect()
}

#[test]
fn when_the_shipped_weights_run_plain_expect_burns_outputs_within_float_rounding() {
    let device = Device::flex();
    let (model, cfg) = weights::load_embedded(&device).unwrap();
    let plain = PlainFlowProjNet::from_model(&model, &cfg).unwrap();
    let mut batch = clouds(11, cfg.num_points, 3);
    // One cloud with only part of its points real (the rest repeat them, as the perception pads).
    let valid = cfg.num_points / 3;
    for j in valid..cfg.num_points {
        batch[2].points[j] = batch[2].points[j % valid];
        batch[2].mask[j] = batch[2].mask[j % valid];
    }
    batch[2].num_valid = valid;
    let want = predict_batch(&model, &cfg, &batch, &device).unwrap();
    let got = plain.predict_batch(&batch).unwrap();
    let (diff, scale) = max_diff(&got, &want);
    eprintln!("plain vs burn: max abs difference {diff:e}, largest output {scale}");
    assert!(scale > 0.1, "outputs too small to compare: {scale}");
    assert!(
        diff <= 2e-5 * scale.max(1.0),
        "plain vs burn: max |Δ| {diff} (scale {scale})"
    );
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g.is_prismatic(), w.is_prismatic());
    }
}

#[test]
fn when_a_fresh_network_of_another_size_runs_plain_expect_burns_outputs() {
    let device = Device::flex();
    device.seed(5);
    let cfg = ModelConfig::tiny(48);
    let model = FlowProjNet::new(&cfg, &device).unwrap();
    let plain = PlainFlowProjNet::from_model(&model, &cfg).unwrap();
    let batch = clouds(12, 48, 4);
    let want = predict_batch(&model, &cfg, &batch, &device).unwrap();
    let got = plain.predict_batch(&batch).unwrap();
    let (diff, scale) = max_diff(&got, &want);
    eprintln!("plain vs burn: max abs difference {diff:e}, largest output {scale}");
    assert!(scale > 0.0);
    assert!(
        diff <= 2e-5 * scale.max(1.0),
        "plain vs burn: max |Δ| {diff} (scale {scale})"
    );
}

#[test]
fn when_the_same_batch_runs_twice_expect_the_same_outputs_bit_for_bit() {
    let device = Device::flex();
    let (model, cfg) = weights::load_embedded(&device).unwrap();
    let plain = PlainFlowProjNet::from_model(&model, &cfg).unwrap();
    let batch = clouds(13, cfg.num_points, 2);
    let a = plain.predict_batch(&batch).unwrap();
    let b = plain.predict_batch(&batch).unwrap();
    assert_eq!(a, b);
    // A cloud's outputs do not depend on the other clouds of its batch.
    let alone = plain.predict_batch(&batch[1..]).unwrap();
    assert_eq!(alone[0], a[1]);
}

#[test]
fn when_a_point_is_nan_expect_an_error_naming_the_cloud_and_point() {
    let device = Device::flex();
    let cfg = ModelConfig::tiny(48);
    let model = FlowProjNet::new(&cfg, &device).unwrap();
    let plain = PlainFlowProjNet::from_model(&model, &cfg).unwrap();
    let mut batch = clouds(14, 48, 2);
    batch[1].points[7][2] = f32::NAN;
    let err = plain.predict_batch(&batch).unwrap_err();
    assert_eq!(
        err,
        InferenceError::Input(InputError::NotFinite { cloud: 1, index: 7 })
    );
    assert!(err.to_string().contains("cloud 1 point 7"), "{err}");
    batch[0].mask.pop();
    let err = plain.predict_batch(&batch).unwrap_err();
    assert!(matches!(
        err,
        InferenceError::Input(InputError::Size {
            cloud: 0,
            field: "mask",
            ..
        })
    ));
    assert!(matches!(
        plain.predict_batch(&[]).unwrap_err(),
        InferenceError::Input(InputError::Empty)
    ));
}
