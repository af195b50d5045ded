//! Ground-truth Articulation Flow and Projection against the simulator's own kinematics.

mod common;

use flowbot_objects::Pose;
use flowbot_twin::config::ObjectConfig;
use flowbot_twin::labels::compute_labels;
use flowbot_twin::{SceneConfig, Twin};
use nalgebra::{Matrix3, Vector3};

fn body_pose(twin: &Twin, body: usize) -> (Vector3<f64>, Matrix3<f64>) {
    let p = twin.data().xpos()[body];
    let m = twin.data().xmat()[body];
    (
        Vector3::new(p[0], p[1], p[2]),
        Matrix3::new(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]),
    )
}

/// Flow labels against the normalised central finite difference of the actual points.
fn check_flow_against_finite_difference(part: &str) {
    let mut twin = common::twin_with_part(part);
    let k = twin.target_part();
    twin.set_part_opening(k, 0.4).unwrap();
    let obs = twin.observe().unwrap();
    let masked: Vec<usize> = (0..obs.points.len()).filter(|i| obs.mask[*i]).collect();
    assert!(
        masked.len() > 50,
        "{part}: only {} masked points",
        masked.len()
    );
    let body = twin.parts()[k].body_id;
    let (x0, r0) = body_pose(&twin, body);
    let local: Vec<Vector3<f64>> = masked
        .iter()
        .map(|&i| r0.transpose() * (Vector3::from(obs.points[i]) - x0))
        .collect();
    let q0 = twin.part_qpos(k);
    let joint = twin.object().parts[k].joint.clone();
    let h = 1e-5;
    let mut moved = |q: f64| {
        twin.set_joint_qpos(&joint, q).unwrap();
        let (x, r) = body_pose(&twin, body);
        local.iter().map(|l| r * l + x).collect::<Vec<_>>()
    };
    let plus = moved(q0 + h);
    let minus = moved(q0 - h);
    let disp: Vec<Vector3<f64>> = plus
        .iter()
        .zip(&minus)
        .map(|(a, b)| (a - b) / (2.0 * h))
        .collect();
    let max = disp.iter().map(|d| d.norm()).fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for (j, &i) in masked.iter().enumerate() {
        let fd = disp[j] / max;
        worst = worst.max((fd - Vector3::from(obs.labels.flow[i])).norm());
    }
    assert!(
        worst < 1e-6,
        "{part}: flow differs from the finite difference by {worst:e}"
    );
}

#[test]
fn when_door_flow_is_compared_with_finite_differences_expect_agreement() {
    check_flow_against_finite_difference("door");
}

#[test]
fn when_drawer_flow_is_compared_with_finite_differences_expect_agreement() {
    check_flow_against_finite_difference("drawer");
}

#[test]
fn when_projection_is_added_to_points_expect_feet_on_axis_and_r_perpendicular() {
    for part in ["door", "drawer"] {
        let mut twin = common::twin_with_part(part);
        twin.set_part_opening(twin.target_part(), 0.7).unwrap();
        let obs = twin.observe().unwrap();
        let w = Vector3::from(obs.axis.axis);
        let v = Vector3::from(obs.axis.origin);
        let mut n = 0;
        for i in 0..obs.points.len() {
            let r = Vector3::from(obs.labels.projection[i]);
            let f = Vector3::from(obs.labels.flow[i]);
            if !obs.mask[i] {
                assert_eq!(r, Vector3::zeros(), "{part}: projection off the part");
                assert_eq!(f, Vector3::zeros(), "{part}: flow off the part");
                continue;
            }
            n += 1;
            let foot = Vector3::from(obs.points[i]) + r;
            assert!(
                (foot - v).cross(&w).norm() < 1e-12,
                "{part}: p + r is {:e} m off the axis",
                (foot - v).cross(&w).norm()
            );
            assert!(r.dot(&w).abs() < 1e-12, "{part}: r·ω = {:e}", r.dot(&w));
        }
        assert!(n > 50, "{part}: {n} masked points");
    }
}

#[test]
fn when_object_base_moves_expect_labels_move_with_it() {
    let make = |pose: Pose| {
        let mut cfg = SceneConfig::default();
        if let ObjectConfig::Cabinet(p) = &mut cfg.object {
            p.pose = pose;
        }
        cfg.task.part = "door".into();
        let mut t = Twin::new(&cfg).unwrap();
        t.set_part_opening(t.target_part(), 0.5).unwrap();
        t
    };
    let mut a = make(Pose {
        position_m: [1.0, 0.0, 0.0],
        yaw_rad: 0.0,
    });
    let b = make(Pose {
        position_m: [1.05, 0.15, 0.0],
        yaw_rad: 0.35,
    });
    let obs = a.observe().unwrap();
    let k = a.target_part();
    let body = a.parts()[k].body_id;
    let (xa, ra) = body_pose(&a, body);
    let (xb, rb) = body_pose(&b, body);
    let masked: Vec<usize> = (0..obs.points.len()).filter(|i| obs.mask[*i]).collect();
    let moved: Vec<[f64; 3]> = masked
        .iter()
        .map(|&i| {
            let p = rb * (ra.transpose() * (Vector3::from(obs.points[i]) - xa)) + xb;
            [p.x, p.y, p.z]
        })
        .collect();
    let lb = compute_labels(&b.articulation_axis(k), &moved, &vec![true; moved.len()]).unwrap();
    let rel = rb * ra.transpose();
    let mut worst = 0.0f64;
    for (j, &i) in masked.iter().enumerate() {
        let fa = rel * Vector3::from(obs.labels.flow[i]);
        let pa = rel * Vector3::from(obs.labels.projection[i]);
        worst = worst
            .max((fa - Vector3::from(lb.flow[j])).norm())
            .max((pa - Vector3::from(lb.projection[j])).norm());
    }
    assert!(worst < 1e-9, "labels did not follow the base: {worst:e}");
    // And the axis itself moved: the origins differ by the base displacement.
    let oa = Vector3::from(a.articulation_axis(k).origin);
    let ob = Vector3::from(b.articulation_axis(k).origin);
    assert!((ob - (rel * (oa - xa) + xb)).norm() < 1e-9);
}

#[test]
fn when_point_cloud_contains_nan_expect_error_naming_the_point() {
    let twin = common::twin_with_part("door");
    let axis = twin.articulation_axis(twin.target_part());
    let pts = [[0.0, 0.0, 0.0], [1.0, f64::NAN, 0.0]];
    let e = compute_labels(&axis, &pts, &[true, true])
        .unwrap_err()
        .to_string();
    assert!(e.contains("point 1") && e.contains("NaN"), "{e}");
}
