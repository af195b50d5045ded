//! The model ensemble: the perception averages the predictions of several networks.

use burn::tensor::Device;
use flowbot_controller::perception::{Perception, PerceptionInput};
use flowbot_flowprojnet::inference::CloudPrediction;
use flowbot_flowprojnet::model_ensemble::{EnsembleError, mean_prediction};
use flowbot_flowprojnet::{FlowProjNet, FlowProjNetPerception, ModelConfig};

/// A small cloud: a panel of `n` points, the right half of it the part.
fn cloud(n: usize) -> (Vec<[f64; 3]>, Vec<bool>) {
    let pts: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let (u, v) = ((i % 8) as f64 / 8.0, (i / 8) as f64 / 8.0);
            [0.8, -0.2 + 0.4 * u, 0.8 + 0.3 * v + 0.01 * u * v]
        })
        .collect();
    let mask = pts.iter().map(|p| p[1] > 0.0).collect();
    (pts, mask)
}

/// A freshly initialised network for clouds of `n` points (each call draws other weights).
fn network(n: usize) -> (FlowProjNet, ModelConfig) {
    let cfg = ModelConfig::tiny(n);
    (FlowProjNet::new(&cfg, &Device::flex()).unwrap(), cfg)
}

fn perception(net: &(FlowProjNet, ModelConfig)) -> FlowProjNetPerception {
    FlowProjNetPerception::new(&net.0, &net.1).unwrap()
}

fn predict(p: &mut FlowProjNetPerception, pts: &[[f64; 3]], mask: &[bool]) -> Vec<[f64; 3]> {
    let input = PerceptionInput {
        points: pts,
        mask,
        camera_position: [0.0, 0.0, 1.5],
    };
    let out = p.predict(&input).unwrap();
    out.flow.iter().chain(&out.projection).copied().collect()
}

#[test]
fn when_a_network_is_its_own_member_expect_its_prediction_bit_for_bit() {
    let (pts, mask) = cloud(48);
    let net = network(48);
    let plain = predict(&mut perception(&net), &pts, &mask);
    let mut twice = perception(&net).with_member(perception(&net)).unwrap();
    assert_eq!(twice.ensemble_size(), 2);
    assert_eq!(predict(&mut twice, &pts, &mask), plain);
}

#[test]
fn when_two_networks_are_averaged_expect_the_mean_of_their_predictions() {
    let (pts, mask) = cloud(48);
    let (na, nb) = (network(48), network(48));
    let a = predict(&mut perception(&na), &pts, &mask);
    let b = predict(&mut perception(&nb), &pts, &mask);
    assert!(
        a.iter().zip(&b).any(|(x, y)| x != y),
        "the two networks predict the same"
    );
    let mut both = perception(&na).with_member(perception(&nb)).unwrap();
    let m = predict(&mut both, &pts, &mask);
    for ((x, y), z) in a.iter().zip(&b).zip(&m) {
        for k in 0..3 {
            let want = (x[k] + y[k]) / 2.0;
            assert!(
                (z[k] - want).abs() < 1e-6,
                "ensemble {} against the mean {want}",
                z[k]
            );
        }
    }
}

#[test]
fn when_a_member_takes_another_cloud_size_expect_an_error_naming_it() {
    let e = perception(&network(48))
        .with_member(perception(&network(64)))
        .unwrap_err();
    assert_eq!(
        e,
        EnsembleError::NumPoints {
            index: 1,
            expected: 48,
            got: 64
        }
    );
    assert!(e.to_string().contains("member 1"), "{e}");
}

#[test]
fn when_predictions_differ_in_length_expect_no_mean() {
    let of = |n: usize| CloudPrediction {
        flow: vec![[1.0; 3]; n],
        projection: vec![[0.5; 3]; n],
        logits: [1.0, -1.0],
    };
    assert!(mean_prediction(&[]).is_none());
    assert!(mean_prediction(&[of(4), of(5)]).is_none());
    assert_eq!(mean_prediction(&[of(4), of(4)]), Some(of(4)));
}
