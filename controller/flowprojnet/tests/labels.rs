//! Augmentation keeps labels consistent; metrics of a perfect prediction are perfect.

use flowbot_controller::articulation::InferenceConfig;
use flowbot_flowprojnet::LabelledCloud;
use flowbot_flowprojnet::augment::{AugmentConfig, augment};
use flowbot_flowprojnet::inference::CloudPrediction;
use flowbot_flowprojnet::metrics::{sample_metrics, summarise};
use flowbot_flowprojnet::synthetic::cabinet;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn projection_of(c: &LabelledCloud, i: usize) -> [f32; 3] {
    let (p, w, o) = (c.input.points[i], c.axis, c.origin_m);
    let d = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    let a = d[0] * w[0] + d[1] * w[1] + d[2] * w[2];
    [a * w[0] - d[0], a * w[1] - d[1], a * w[2] - d[2]]
}

#[test]
fn when_rotated_tilted_and_resized_expect_projection_labels_still_match_axis() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let cfg = AugmentConfig {
        max_yaw_rad: std::f32::consts::PI,
        max_view_roll_rad: std::f32::consts::PI,
        view_roll_probability: 1.0,
        max_slide_tilt_rad: std::f32::consts::FRAC_PI_2,
        slide_tilt_probability: 1.0,
        max_scale: 1.4,
        max_axis_stretch: 1.5,
        jitter_m: 0.0,
    };
    for prismatic in [false, true] {
        let c = cabinet(&mut rng, 200, prismatic);
        let r = augment(&c, &cfg, &mut rng);
        assert!(r.input.points != c.input.points);
        for i in r.masked_indices() {
            let want = projection_of(&r, i);
            for k in 0..3 {
                assert!((r.projection[i][k] - want[k]).abs() < 1e-4, "point {i}");
            }
            // Flow stays perpendicular to the projection for a revolute part.
            if !prismatic {
                let f = r.flow[i];
                let d: f32 = (0..3).map(|k| f[k] * r.projection[i][k]).sum();
                assert!(d.abs() < 1e-4);
            }
        }
    }
}

#[test]
fn when_prediction_equals_labels_expect_perfect_metrics() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let ms: Vec<_> = [false, true]
        .iter()
        .map(|&prismatic| {
            let c = cabinet(&mut rng, 300, prismatic);
            let pred = CloudPrediction {
                flow: c.flow.clone(),
                projection: c.projection.clone(),
                logits: if prismatic { [0.0, 1.0] } else { [1.0, 0.0] },
            };
            sample_metrics(&c, &pred, &InferenceConfig::default())
        })
        .collect();
    for m in &ms {
        assert!((m.flow_cosine - 1.0).abs() < 1e-9);
        assert!(m.flow_rmse < 1e-9 && m.projection_error_m < 1e-9);
        assert!(m.axis_error_deg.unwrap() < 0.1, "{m:?}");
        assert!(m.class_correct);
    }
    assert!(ms[0].origin_error_m.unwrap() < 1e-3);
    assert!(ms[1].origin_error_m.is_none());
    let s = summarise(&ms);
    assert_eq!(s.samples, 2);
    assert_eq!(s.class_accuracy, 1.0);
}
