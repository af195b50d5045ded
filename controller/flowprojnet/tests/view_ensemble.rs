//! View ensemble: the plain case is the plain prediction, rolled copies are turned back, and bad
//! roll lists are refused by position.

use burn::tensor::Device;
use flowbot_flowprojnet::FlowProjNetPerception;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::inference::{BurnForward, predict_batch};
use flowbot_flowprojnet::model::FlowProjNet;
use flowbot_flowprojnet::synthetic::cabinet;
use flowbot_flowprojnet::view_ensemble::{ViewRollError, predict_view_ensemble, validate_rolls};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn burn<'a>(model: &'a FlowProjNet, cfg: &'a ModelConfig, device: &'a Device) -> BurnForward<'a> {
    BurnForward { model, cfg, device }
}

/// Rodrigues rotation of `v` about the unit `k` by `a` [rad].
fn rot(k: [f32; 3], a: f32, v: [f32; 3]) -> [f32; 3] {
    let (s, c) = a.sin_cos();
    let kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
    let x = [
        k[1] * v[2] - k[2] * v[1],
        k[2] * v[0] - k[0] * v[2],
        k[0] * v[1] - k[1] * v[0],
    ];
    std::array::from_fn(|i| v[i] * c + x[i] * s + k[i] * kv * (1.0 - c))
}

#[test]
fn when_the_only_roll_is_zero_expect_the_plain_prediction_bit_for_bit() {
    let device = Device::flex();
    let cfg = ModelConfig::tiny(48);
    let model = FlowProjNet::new(&cfg, &device).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let cloud = cabinet(&mut rng, 48, false).input;
    let plain = predict_batch(&model, &cfg, std::slice::from_ref(&cloud), &device)
        .unwrap()
        .pop()
        .unwrap();
    let ens = predict_view_ensemble(
        &burn(&model, &cfg, &device),
        &cloud,
        [2.0, 0.0, 1.2],
        &[0.0],
    )
    .unwrap();
    assert_eq!(plain, ens);
}

#[test]
fn when_two_rolls_are_averaged_expect_each_copy_turned_back_by_its_own_roll() {
    let device = Device::flex();
    let cfg = ModelConfig::tiny(48);
    let model = FlowProjNet::new(&cfg, &device).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let cloud = cabinet(&mut rng, 48, true).input;
    let camera = [2.0f32, 0.5, 1.4];
    let a = 0.6f32;
    // The same by hand: roll the cloud about the line of sight, predict, roll the outputs back.
    let n = cloud.num_valid as f32;
    let c: [f32; 3] = std::array::from_fn(|k| {
        cloud.points[..cloud.num_valid]
            .iter()
            .map(|p| p[k])
            .sum::<f32>()
            / n
    });
    let d: [f32; 3] = std::array::from_fn(|k| c[k] - camera[k]);
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let sight = d.map(|x| x / len);
    let mut rolled = cloud.clone();
    for p in &mut rolled.points {
        let q = rot(sight, a, std::array::from_fn(|k| p[k] - c[k]));
        *p = std::array::from_fn(|k| q[k] + c[k]);
    }
    let outs = predict_batch(&model, &cfg, &[cloud.clone(), rolled], &device).unwrap();
    let ens =
        predict_view_ensemble(&burn(&model, &cfg, &device), &cloud, camera, &[0.0, a]).unwrap();
    for i in 0..cloud.points.len() {
        let back_f = rot(sight, -a, outs[1].flow[i]);
        let back_r = rot(sight, -a, outs[1].projection[i]);
        for k in 0..3 {
            let f = 0.5 * (outs[0].flow[i][k] + back_f[k]);
            let r = 0.5 * (outs[0].projection[i][k] + back_r[k]);
            assert!((ens.flow[i][k] - f).abs() < 1e-4, "flow {i} {k}");
            assert!(
                (ens.projection[i][k] - r).abs() < 1e-4,
                "projection {i} {k}"
            );
        }
    }
    let l0 = 0.5 * (outs[0].logits[0] + outs[1].logits[0]);
    assert!((ens.logits[0] - l0).abs() < 1e-5);
}

#[test]
fn when_roll_lists_are_empty_too_long_or_not_finite_expect_errors_naming_them() {
    assert_eq!(validate_rolls(&[]), Err(ViewRollError::Count(0)));
    assert_eq!(validate_rolls(&[0.1; 17]), Err(ViewRollError::Count(17)));
    let err = validate_rolls(&[0.0, f32::NAN]).unwrap_err();
    assert!(
        matches!(err, ViewRollError::Angle { index: 1, .. }),
        "{err}"
    );
    assert!(matches!(
        validate_rolls(&[7.0]),
        Err(ViewRollError::Angle { index: 0, .. })
    ));
    validate_rolls(&[0.0, 0.5, -0.5]).unwrap();
    let cfg = ModelConfig::tiny(32);
    let model = FlowProjNet::new(&cfg, &Device::flex()).unwrap();
    let err = FlowProjNetPerception::new(&model, &cfg)
        .unwrap()
        .with_view_rolls(&[f32::INFINITY])
        .unwrap_err();
    assert!(err.to_string().contains("angle 0"), "{err}");
}
