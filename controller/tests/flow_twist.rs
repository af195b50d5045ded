//! Twist fit of a flow field: exact on rigid flows, degenerate inputs refused.

use flowbot_controller::flow_twist::fit_flow_twist;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod common;
use common::unit;

/// A flat panel of points (a door leaf) with a random pose, its centre at `centre`.
fn panel(rng: &mut ChaCha8Rng, centre: Vector3<f64>) -> Vec<Vector3<f64>> {
    let u = unit(rng);
    let v = u.cross(&unit(rng)).normalize();
    (0..200)
        .map(|_| centre + u * rng.random_range(-0.3..0.3) + v * rng.random_range(-0.2..0.2))
        .collect()
}

fn arr(v: &[Vector3<f64>]) -> Vec<[f64; 3]> {
    v.iter().map(|p| [p.x, p.y, p.z]).collect()
}

#[test]
fn when_the_flow_is_an_exact_rotation_expect_its_axis_and_a_clear_rotational_share() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..500 {
        let w = unit(&mut rng);
        let origin = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        // The panel's centre lies 0.1 … 0.5 m from the axis.
        let off = w.cross(&unit(&mut rng)).normalize() * rng.random_range(0.1..0.5);
        let along = w * rng.random_range(-0.5..0.5);
        let pts = panel(&mut rng, origin + off + along);
        let raw: Vec<Vector3<f64>> = pts.iter().map(|p| w.cross(&(p - origin))).collect();
        let max = raw.iter().map(|f| f.norm()).fold(0.0, f64::max);
        let flow: Vec<Vector3<f64>> = raw.iter().map(|f| f / max).collect();
        let t = fit_flow_twist(&arr(&pts), &arr(&flow), &vec![true; pts.len()]).unwrap();
        let (a, o) = t.axis_line().unwrap();
        assert!(a.dot(&w) > 1.0 - 1e-9, "axis {a:?} against {w:?}");
        assert!((o - origin).cross(&w).norm() < 1e-7, "origin off the axis");
        assert!(
            t.residual_fraction < 1e-12,
            "residual {}",
            t.residual_fraction
        );
        // The rotation about the panel's own centre carries a share of the energy that only
        // vanishes when the axis is far away; 0.5 m against a 0.36 m panel keeps it above 0.04.
        assert!(
            t.rotational_fraction > 0.04,
            "share {}",
            t.rotational_fraction
        );
    }
}

#[test]
fn when_the_flow_is_a_translation_expect_no_rotation_and_no_axis() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..200 {
        let pts = panel(&mut rng, Vector3::new(0.7, 0.1, 0.9));
        let d = unit(&mut rng);
        let flow = vec![[d.x, d.y, d.z]; pts.len()];
        let t = fit_flow_twist(&arr(&pts), &flow, &vec![true; pts.len()]).unwrap();
        assert!(
            t.rotational_fraction < 1e-20,
            "share {}",
            t.rotational_fraction
        );
        assert!((t.linear - d).norm() < 1e-12);
        assert!(t.axis_line().is_none());
    }
}

#[test]
fn when_masked_points_are_collinear_few_or_without_flow_expect_none() {
    let line: Vec<[f64; 3]> = (0..50).map(|i| [0.01 * i as f64, 0.2, 0.3]).collect();
    let flow = vec![[0.0, 1.0, 0.0]; 50];
    assert!(fit_flow_twist(&line, &flow, &[true; 50]).is_none());
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let pts = arr(&panel(&mut rng, Vector3::zeros()));
    let n = pts.len();
    let mut few = vec![false; n];
    few[0] = true;
    few[1] = true;
    assert!(fit_flow_twist(&pts, &vec![[0.0, 1.0, 0.0]; n], &few).is_none());
    assert!(fit_flow_twist(&pts, &vec![[0.0; 3]; n], &vec![true; n]).is_none());
}

#[test]
fn when_some_entries_are_not_finite_or_unmasked_expect_them_ignored() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let pts = panel(&mut rng, Vector3::new(0.5, 0.0, 1.0));
    let w = Vector3::z();
    let origin = Vector3::new(0.0, 0.0, 1.0);
    let mut flow: Vec<[f64; 3]> = arr(&pts
        .iter()
        .map(|p| w.cross(&(p - origin)))
        .collect::<Vec<_>>());
    let mut mask = vec![true; pts.len()];
    flow[3] = [f64::NAN, 0.0, 0.0];
    flow[4] = [100.0, -50.0, 3.0];
    mask[4] = false;
    let t = fit_flow_twist(&arr(&pts), &flow, &mask).unwrap();
    assert_eq!(t.points, pts.len() - 2);
    let (a, o) = t.axis_line().unwrap();
    assert!(a.dot(&w) > 1.0 - 1e-9);
    assert!((o - origin).cross(&w).norm() < 1e-7);
}
