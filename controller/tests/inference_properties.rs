//! Seeded property tests of articulation inference and trajectory planning.
//!
//! Cases per property: `FLOWBOT_PROPERTY_CASES` (default 10,000; set 1000000 for the long run).

use flowbot_controller::articulation::{
    Aggregation, ArticulationEstimate, ArticulationType, InferenceConfig, InferenceError,
    InferenceMode, check_type, infer,
};
use flowbot_controller::planning::{prismatic_trajectory, revolute_trajectory, rodrigues};
use nalgebra::{Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod common;
use common::unit;

fn cases() -> usize {
    std::env::var("FLOWBOT_PROPERTY_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

struct Part {
    points: Vec<[f64; 3]>,
    flow: Vec<[f64; 3]>,
    proj: Vec<[f64; 3]>,
    mask: Vec<bool>,
    axis: Vector3<f64>,
    origin: Vector3<f64>,
}

/// The revolute estimate of `part` with the default settings but `aggregation`.
fn infer_revolute_with(part: &Part, aggregation: Aggregation) -> ArticulationEstimate {
    let cfg = InferenceConfig {
        aggregation,
        ..Default::default()
    };
    infer(
        &part.points,
        &part.flow,
        &part.proj,
        &part.mask,
        ArticulationType::Revolute,
        &cfg,
    )
    .unwrap()
}

/// A door-like part: points on a panel that contains the axis, labels from eq. 1 and 3.
fn revolute_part(rng: &mut ChaCha8Rng, n: usize) -> Part {
    let axis = unit(rng);
    let origin = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(0.0..1.0),
    );
    let out = axis.cross(&unit(rng)).normalize();
    let (mut points, mut flow, mut proj) = (vec![], vec![], vec![]);
    let width = rng.random_range(0.1..0.8);
    let mut max = 0.0f64;
    for _ in 0..n {
        let p = origin + axis * rng.random_range(-0.4..0.4) + out * rng.random_range(0.02..width);
        max = max.max(axis.cross(&(p - origin)).norm());
        points.push([p.x, p.y, p.z]);
    }
    for q in &points {
        let d = Vector3::from(*q) - origin;
        let f = axis.cross(&d) / max;
        let r = -(d - axis * axis.dot(&d));
        flow.push([f.x, f.y, f.z]);
        proj.push([r.x, r.y, r.z]);
    }
    // Points off the part, with zero labels.
    for _ in 0..n / 4 {
        points.push([
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ]);
        flow.push([0.0; 3]);
        proj.push([0.0; 3]);
    }
    let mask = (0..points.len()).map(|i| i < n).collect();
    Part {
        points,
        flow,
        proj,
        mask,
        axis,
        origin,
    }
}

fn line_distance(p: &Vector3<f64>, o: &Vector3<f64>, w: &Vector3<f64>) -> f64 {
    (p - o).cross(w).norm()
}

#[test]
fn when_labels_are_exact_expect_revolute_axis_and_origin_recovered_in_every_mode() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let modes = [InferenceMode::Combined, InferenceMode::ApOnly];
    let aggs = [
        Aggregation::Mean,
        Aggregation::Median,
        Aggregation::Trimmed { trim_fraction: 0.2 },
        Aggregation::InverseRadius { power: 1.5 },
    ];
    for case in 0..cases() {
        let n = rng.random_range(12..60);
        let part = revolute_part(&mut rng, n);
        let cfg = InferenceConfig {
            mode: modes[case % 2],
            aggregation: aggs[(case / 2) % 4],
            twist_axis_weight: [0.0, 0.5, 1.0][case % 5 % 3],
            ..Default::default()
        };
        let est = infer(
            &part.points,
            &part.flow,
            &part.proj,
            &part.mask,
            ArticulationType::Revolute,
            &cfg,
        )
        .unwrap();
        let off = est.axis.cross(&part.axis).norm();
        assert!(off < 1e-9, "case {case}: axis off by {off:e} rad ({cfg:?})");
        assert!(
            line_distance(&est.origin, &part.origin, &part.axis) < 1e-9,
            "case {case}: origin off the axis"
        );
        assert!(
            (est.inlier_fraction - 1.0).abs() < 1e-12,
            "case {case}: inliers {}",
            est.inlier_fraction
        );
        // Positive rotation about the estimate moves the points along the flow.
        let i = 0;
        let v = est
            .axis
            .cross(&(Vector3::from(part.points[i]) - est.origin));
        assert!(
            v.dot(&Vector3::from(part.flow[i])) > 0.0,
            "case {case}: axis sign does not open"
        );
    }
}

#[test]
fn when_prismatic_flow_is_exact_expect_axis_recovered() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for case in 0..cases() {
        let axis = unit(&mut rng);
        let n = rng.random_range(10..50);
        let points: Vec<[f64; 3]> = (0..n)
            .map(|_| {
                [
                    rng.random::<f64>(),
                    rng.random::<f64>(),
                    rng.random::<f64>(),
                ]
            })
            .collect();
        let flow = vec![[axis.x, axis.y, axis.z]; n];
        let proj = vec![[0.0; 3]; n];
        let est = infer(
            &points,
            &flow,
            &proj,
            &vec![true; n],
            ArticulationType::Prismatic,
            &InferenceConfig::default(),
        )
        .unwrap();
        assert!(
            est.axis.cross(&axis).norm() < 1e-9 && est.axis.dot(&axis) > 0.0,
            "case {case}: {est:?} vs {axis:?}"
        );
    }
}

#[test]
fn when_input_is_arbitrary_expect_no_panic_and_never_a_nan_axis() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for case in 0..cases() {
        let n = rng.random_range(0..40);
        let mut v = || -> [f64; 3] {
            match rng.random_range(0..10) {
                0 => [0.0; 3],
                1 => [f64::NAN, 0.0, 1.0],
                2 => [1e-300, 0.0, 0.0],
                _ => [
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                ],
            }
        };
        let points: Vec<[f64; 3]> = (0..n).map(|_| v()).collect();
        let flow: Vec<[f64; 3]> = (0..n).map(|_| v()).collect();
        let proj: Vec<[f64; 3]> = (0..n).map(|_| v()).collect();
        let mask: Vec<bool> = (0..n).map(|_| rng.random_bool(0.8)).collect();
        let kind = if case % 2 == 0 {
            ArticulationType::Revolute
        } else {
            ArticulationType::Prismatic
        };
        if let Ok(est) = infer(
            &points,
            &flow,
            &proj,
            &mask,
            kind,
            &InferenceConfig {
                min_points: 3,
                ..Default::default()
            },
        ) {
            assert!(
                est.axis.iter().all(|x| x.is_finite()) && (est.axis.norm() - 1.0).abs() < 1e-9,
                "case {case}: {est:?}"
            );
            assert!(
                est.origin.iter().all(|x| x.is_finite()),
                "case {case}: {est:?}"
            );
        }
    }
}

#[test]
fn when_input_is_degenerate_expect_the_matching_typed_error() {
    let n = 20;
    let pts: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 * 0.01, 0.0, 0.0]).collect();
    let zero = vec![[0.0; 3]; n];
    let f = vec![[0.0, 1.0, 0.0]; n];
    let all = vec![true; n];
    let cfg = InferenceConfig::default();
    assert_eq!(
        infer(&pts, &zero, &zero, &all, ArticulationType::Revolute, &cfg),
        Err(InferenceError::ZeroFlow)
    );
    // r parallel to f everywhere: no axis.
    assert_eq!(
        infer(&pts, &f, &f, &all, ArticulationType::Revolute, &cfg),
        Err(InferenceError::DegenerateProjection)
    );
    let few: Vec<bool> = (0..n).map(|i| i < 3).collect();
    assert_eq!(
        infer(&pts, &f, &f, &few, ArticulationType::Prismatic, &cfg),
        Err(InferenceError::TooFewPoints {
            found: 3,
            needed: 10
        })
    );
    let mut nan = f.clone();
    nan[7][1] = f64::NAN;
    assert_eq!(
        infer(&pts, &nan, &f, &all, ArticulationType::Prismatic, &cfg),
        Err(InferenceError::NotFinite {
            field: "flow",
            index: 7
        })
    );
    assert!(matches!(
        infer(&pts, &f[..3], &f, &all, ArticulationType::Prismatic, &cfg),
        Err(InferenceError::LengthMismatch { field: "flow", .. })
    ));
    // Opposite flows cancel.
    let cancel: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            if i % 2 == 0 {
                [1.0, 0.0, 0.0]
            } else {
                [-1.0, 0.0, 0.0]
            }
        })
        .collect();
    assert_eq!(
        infer(
            &pts,
            &cancel,
            &zero,
            &all,
            ArticulationType::Prismatic,
            &cfg
        ),
        Err(InferenceError::InconsistentAxis)
    );
}

#[test]
fn when_a_quarter_of_the_mask_is_wrong_part_points_expect_robust_aggregation_to_beat_the_mean() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (mut err_mean, mut err_trim) = (0.0, 0.0);
    for _ in 0..200 {
        let mut part = revolute_part(&mut rng, 40);
        for i in 0..10 {
            let w = unit(&mut rng);
            part.flow[i] = [w.x, w.y, w.z];
            let r = unit(&mut rng) * 0.3;
            part.proj[i] = [r.x, r.y, r.z];
        }
        let run = |aggregation| {
            let e = infer_revolute_with(&part, aggregation);
            (e.axis.angle(&part.axis), e.inlier_fraction)
        };
        let (m, _) = run(Aggregation::Mean);
        let (t, inl) = run(Aggregation::Trimmed { trim_fraction: 0.3 });
        assert!(
            inl <= 0.9,
            "inlier fraction {inl} should reflect the outliers"
        );
        err_mean += m;
        err_trim += t;
    }
    assert!(
        err_trim < 0.5 * err_mean,
        "trimmed {err_trim} vs mean {err_mean}"
    );
}

#[test]
fn when_projection_errors_grow_with_the_radius_expect_inverse_radius_weights_to_beat_the_mean() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut err_mean, mut err_inv) = (0.0, 0.0);
    for _ in 0..200 {
        let mut part = revolute_part(&mut rng, 40);
        // Each projection off by up to 30 % of its length, in a random direction.
        for i in 0..40 {
            let r = Vector3::from(part.proj[i]);
            let noisy = r + unit(&mut rng) * (r.norm() * rng.random_range(0.0..0.3));
            part.proj[i] = [noisy.x, noisy.y, noisy.z];
        }
        let run = |aggregation| {
            let e = infer_revolute_with(&part, aggregation);
            line_distance(&e.origin, &part.origin, &part.axis)
        };
        err_mean += run(Aggregation::Mean);
        err_inv += run(Aggregation::InverseRadius { power: 2.0 });
    }
    assert!(
        err_inv < 0.7 * err_mean,
        "inverse radius {err_inv} vs mean {err_mean}"
    );
}

#[test]
fn when_trajectories_are_planned_expect_the_grasp_stays_fixed_in_the_part_frame() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for case in 0..cases() {
        let axis = unit(&mut rng);
        let origin = Vector3::new(
            rng.random::<f64>(),
            rng.random::<f64>(),
            rng.random::<f64>(),
        );
        let p0 = origin + unit(&mut rng) * rng.random_range(0.1..0.8);
        let q0 = Rotation3::from_scaled_axis(unit(&mut rng) * rng.random_range(0.0..3.0));
        let phi = rng.random_range(-2.0..2.0);
        let k = rng.random_range(1..40);
        let tr = revolute_trajectory(&p0, &q0, &axis, &origin, phi, k);
        assert_eq!(tr.len(), k + 1);
        let local0 = q0.inverse() * (p0 - origin);
        for (i, w) in tr.iter().enumerate() {
            let local = w.rotation.inverse() * (w.position - origin);
            assert!(
                (local - local0).norm() < 1e-9,
                "case {case} step {i}: grasp slides on the part"
            );
            let expect = rodrigues(&axis, phi * i as f64 / k as f64) * q0;
            assert!(
                (w.rotation.matrix() - expect.matrix()).norm() < 1e-9,
                "case {case} step {i}: orientation not carried"
            );
        }
        let l = rng.random_range(0.0..0.6);
        let pr = prismatic_trajectory(&p0, &q0, &axis, l, k);
        for (i, w) in pr.iter().enumerate() {
            assert!((w.position - (p0 + axis * (l * i as f64 / k as f64))).norm() < 1e-12);
            assert_eq!(w.rotation, q0);
        }
    }
}

#[test]
fn when_the_projection_tilts_the_axis_expect_the_twist_weight_to_pull_it_back_to_the_flow() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut shown = 0usize;
    for case in 0..cases() / 10 {
        let part = revolute_part(&mut rng, 200);
        // Projections of a hinge tilted by 20° within the panel's plane (about its normal): the
        // flow still shows the true axis.
        let n_part = part.mask.iter().filter(|m| **m).count();
        let centroid: Vector3<f64> = part.points[..n_part]
            .iter()
            .map(|p| Vector3::from(*p))
            .sum::<Vector3<f64>>()
            / n_part as f64;
        let lever = (centroid - part.origin) - part.axis * part.axis.dot(&(centroid - part.origin));
        let tilt = Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(part.axis.cross(&lever)),
            20f64.to_radians(),
        );
        let tilted = tilt * part.axis;
        let proj: Vec<[f64; 3]> = part
            .points
            .iter()
            .zip(&part.mask)
            .map(|(p, m)| {
                if !m {
                    return [0.0; 3];
                }
                let d = Vector3::from(*p) - part.origin;
                let r = -(d - tilted * tilted.dot(&d));
                [r.x, r.y, r.z]
            })
            .collect();
        let angle = |w: f64| {
            let cfg = InferenceConfig {
                twist_axis_weight: w,
                ..Default::default()
            };
            let est = infer(
                &part.points,
                &part.flow,
                &proj,
                &part.mask,
                ArticulationType::Revolute,
                &cfg,
            )
            .unwrap();
            est.axis.dot(&part.axis).abs().min(1.0).acos().to_degrees()
        };
        let (a0, a5, a1) = (angle(0.0), angle(0.5), angle(1.0));
        assert!(a1 < 1e-4, "case {case}: twist only is {a1}° off");
        assert!(a5 <= a0 + 1e-9, "case {case}: {a0} ≥ {a5} expected");
        if a0 > 1.0 {
            shown += 1;
            assert!(
                a5 < a0 && a5 > a1,
                "case {case}: {a0} > {a5} > {a1} expected"
            );
        }
    }
    // The Gram-Schmidt step undoes part of the tilt; most cases must still show it.
    assert!(
        shown * 2 > cases() / 10,
        "the tilt showed in {shown} cases only"
    );
}

#[test]
fn when_a_prismatic_call_meets_a_turning_flow_expect_revolute_and_otherwise_no_change() {
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let cfg = InferenceConfig::default();
    assert_eq!(cfg.prismatic_max_rotational_fraction, 0.03);
    let off = InferenceConfig {
        prismatic_max_rotational_fraction: 1.0,
        ..Default::default()
    };
    for case in 0..cases() / 10 {
        let part = revolute_part(&mut rng, 100);
        let (p, f, m) = (&part.points, &part.flow, &part.mask);
        // A door hinged at its edge: its flow turns, whatever the classifier said.
        assert_eq!(
            check_type(p, f, m, ArticulationType::Prismatic, &cfg),
            ArticulationType::Revolute,
            "case {case}"
        );
        assert_eq!(
            check_type(p, f, m, ArticulationType::Revolute, &cfg),
            ArticulationType::Revolute
        );
        // The check off: the classifier's word stands.
        assert_eq!(
            check_type(p, f, m, ArticulationType::Prismatic, &off),
            ArticulationType::Prismatic
        );
        // A uniform flow (a drawer) stays prismatic, and a revolute call is never changed.
        let d = unit(&mut rng);
        let uniform = vec![[d.x, d.y, d.z]; p.len()];
        for kind in [ArticulationType::Prismatic, ArticulationType::Revolute] {
            assert_eq!(check_type(p, &uniform, m, kind, &cfg), kind, "case {case}");
        }
    }
}
