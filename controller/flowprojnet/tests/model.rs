//! Network shapes, input checks and the perception wrapper.

use burn::module::Module;
use burn::tensor::Device;
use flowbot_controller::perception::{Perception, PerceptionError, PerceptionInput};
use flowbot_flowprojnet::FlowProjNetPerception;
use flowbot_flowprojnet::config::{InputCentre, ModelConfig};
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
    FlowProjNetPerception::new(&model, &cfg)
        .unwrap()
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

/// Mean of the points whose index `keep` accepts (f64 sums).
fn mean_of(points: &[[f32; 3]], keep: impl Fn(usize) -> bool) -> [f64; 3] {
    let mut s = [0f64; 3];
    let mut n = 0usize;
    for (_, p) in points.iter().enumerate().filter(|(i, _)| keep(*i)) {
        for k in 0..3 {
            s[k] += p[k] as f64;
        }
        n += 1;
    }
    [s[0] / n as f64, s[1] / n as f64, s[2] / n as f64]
}

#[test]
fn when_the_input_is_part_centred_expect_the_part_mean_subtracted() {
    let device = Device::flex();
    let mut cfg = ModelConfig::tiny(64);
    cfg.centre = InputCentre::Part;
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let c = cabinet(&mut rng, 64, false).input;
    assert!(c.mask.iter().any(|&m| m) && !c.mask.iter().all(|&m| m));
    let valid = c.num_valid;
    let part = mean_of(&c.points, |i| i < valid && c.mask[i]);
    let cloud = mean_of(&c.points, |i| i < valid);
    let x = NetInput::build(std::slice::from_ref(&c), &cfg, &device).unwrap();
    for k in 0..3 {
        assert!((x.centres_m[0][k] as f64 - part[k]).abs() < 1e-5, "{k}");
    }
    // The part's mean is not the cloud's, so the choice is visible.
    let gap = (0..3).map(|k| (part[k] - cloud[k]).powi(2)).sum::<f64>();
    assert!(gap.sqrt() > 1e-2, "part and cloud means coincide: {gap}");
    // The network sees the part around the origin: the skip channel's xyz over the part.
    let skip: Vec<f32> = x.skip0.into_data().try_to_vec::<f32>().unwrap();
    let seen: Vec<[f32; 3]> = skip.chunks(4).map(|r| [r[0], r[1], r[2]]).collect();
    let centred = mean_of(&seen, |i| i < valid && c.mask[i]);
    assert!(centred.iter().all(|v| v.abs() < 1e-5), "{centred:?}");

    // With no part point the cloud's mean is used.
    let mut bare = c.clone();
    bare.mask.iter_mut().for_each(|m| *m = false);
    let x = NetInput::build(&[bare], &cfg, &device).unwrap();
    for k in 0..3 {
        assert!((x.centres_m[0][k] as f64 - cloud[k]).abs() < 1e-5, "{k}");
    }
    // The default centres on the cloud.
    cfg.centre = InputCentre::Cloud;
    let x = NetInput::build(&[c], &cfg, &device).unwrap();
    for k in 0..3 {
        assert!((x.centres_m[0][k] as f64 - cloud[k]).abs() < 1e-5, "{k}");
    }
}

#[test]
fn when_a_stored_config_has_no_centre_expect_the_cloud_centre() {
    let mut json = serde_json::to_value(ModelConfig::default()).unwrap();
    json.as_object_mut().unwrap().remove("centre");
    let cfg: ModelConfig = serde_json::from_value(json).unwrap();
    assert_eq!(cfg.centre, InputCentre::Cloud);
    assert_eq!(cfg, ModelConfig::default());
    let bad = serde_json::json!({"centre": "elsewhere"});
    let mut json = serde_json::to_value(ModelConfig::default()).unwrap();
    json.as_object_mut()
        .unwrap()
        .insert("centre".into(), bad["centre"].clone());
    let err = serde_json::from_value::<ModelConfig>(json).unwrap_err();
    assert!(err.to_string().contains("elsewhere"), "{err}");
}

#[test]
fn when_the_flowbot3d_sizes_are_built_expect_about_its_published_parameter_count() {
    let cfg = ModelConfig::flowbot3d_size();
    cfg.validate().unwrap();
    let model = FlowProjNet::new(&cfg, &Device::flex()).unwrap();
    let params = model.num_params();
    println!("FlowBot3D-size FlowProjNet parameters: {params}");
    // FlowBot3D's network has about 1.4 M parameters; the default is about 6 times smaller.
    assert!((1_000_000..2_000_000).contains(&params), "{params}");
    let small = FlowProjNet::new(&ModelConfig::default(), &Device::flex())
        .unwrap()
        .num_params();
    assert!(params > 4 * small, "{params} against {small}");
}
