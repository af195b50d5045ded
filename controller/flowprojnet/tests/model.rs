//! Network shapes, input checks and the perception wrapper.

use burn::module::Module;
use burn::tensor::Device;
use flowbot_controller::perception::{Perception, PerceptionError, PerceptionInput};
use flowbot_flowprojnet::FlowProjNetPerception;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::input::{InputError, NetInput};
use flowbot_flowprojnet::model::FlowProjNet;
use flowbot_flowprojnet::synthetic::cabinet;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn when_forward_expect_point_and_class_shapes() {
    let device = Device::flex();
    let cfg = ModelConfig::default();
    let model = FlowProjNet::new(&cfg, &device).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let clouds: Vec<_> = (0..2)
        .map(|i| cabinet(&mut rng, cfg.num_points, i == 1).input)
        .collect();
    let x = NetInput::build(&clouds, &cfg, &device).unwrap();
    let out = model.forward(&x);
    assert_eq!(out.point.dims(), [2 * cfg.num_points, 6]);
    assert_eq!(out.logits.dims(), [2, 2]);
    let params = model.num_params();
    println!("default FlowProjNet parameters: {params}");
    assert!(params > 50_000 && params < 1_000_000, "{params}");
}

#[test]
fn when_cloud_has_nan_expect_error_naming_point() {
    let device = Device::flex();
    let cfg = ModelConfig::tiny(32);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut c = cabinet(&mut rng, 32, false).input;
    c.points[7][1] = f32::NAN;
    let err = NetInput::build(&[c], &cfg, &device).unwrap_err();
    assert_eq!(err, InputError::NotFinite { cloud: 0, index: 7 });
    assert!(err.to_string().contains("point 7"));
}

#[test]
fn when_cloud_has_wrong_size_expect_size_error() {
    let device = Device::flex();
    let cfg = ModelConfig::tiny(32);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let c = cabinet(&mut rng, 31, false).input;
    assert!(matches!(
        NetInput::build(&[c], &cfg, &device),
        Err(InputError::Size {
            field: "points",
            got: 31,
            ..
        })
    ));
}

#[test]
fn when_config_invalid_expect_error_naming_field() {
    let mut cfg = ModelConfig::tiny(32);
    cfg.sa2.radius_m = -1.0;
    let err = FlowProjNet::new(&cfg, &Device::flex()).unwrap_err();
    assert!(err.to_string().contains("sa2"), "{err}");
}

fn perception(n: usize) -> FlowProjNetPerception {
    let cfg = ModelConfig::tiny(n);
    let model = FlowProjNet::new(&cfg, &Device::flex()).unwrap();
    FlowProjNetPerception::new(model, cfg)
        .with_threads(1)
        .unwrap()
}

fn f64_cloud(n: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<bool>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let c = cabinet(&mut rng, n, false);
    (
        c.input
            .points
            .iter()
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect(),
        c.input.mask,
    )
}

#[test]
fn when_perception_gets_larger_or_smaller_cloud_expect_outputs_for_every_point() {
    let mut p = perception(64);
    for len in [200usize, 64, 20] {
        let (pts, mask) = f64_cloud(len, 4);
        let input = PerceptionInput {
            points: &pts,
            mask: &mask,
            camera_position: [1.0, 0.0, 1.0],
        };
        let pred = p.predict(&input).unwrap();
        assert_eq!(pred.flow.len(), len);
        assert_eq!(pred.projection.len(), len);
        assert!(pred.kind.is_some());
        pred.check_finite().unwrap();
    }
}

#[test]
fn when_perception_cloud_has_nan_expect_error_naming_index() {
    let mut p = perception(64);
    let (mut pts, mask) = f64_cloud(100, 5);
    pts[42][2] = f64::NAN;
    let input = PerceptionInput {
        points: &pts,
        mask: &mask,
        camera_position: [1.0, 0.0, 1.0],
    };
    match p.predict(&input) {
        Err(PerceptionError::Failed(m)) => assert!(m.contains("point 42"), "{m}"),
        other => panic!("expected an error, got {other:?}"),
    }
}

#[test]
fn when_perception_mask_length_differs_expect_error() {
    let mut p = perception(64);
    let (pts, mut mask) = f64_cloud(100, 6);
    mask.pop();
    let input = PerceptionInput {
        points: &pts,
        mask: &mask,
        camera_position: [1.0, 0.0, 1.0],
    };
    assert!(matches!(p.predict(&input), Err(PerceptionError::Failed(_))));
}
