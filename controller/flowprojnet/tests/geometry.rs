//! Geometry preparation against brute-force references.

use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::geometry::{CloudGeometry, ball_query, sample_centroids, three_nn};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cloud(n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            [
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
            ]
        })
        .collect()
}

fn d2(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    (0..3).map(|k| (a[k] - b[k]) * (a[k] - b[k])).sum()
}

#[test]
fn when_ball_query_expect_first_k_in_radius_padded_with_first() {
    let pts = cloud(300, 1);
    let centres: Vec<[f32; 3]> = pts[..20].to_vec();
    let (r, k) = (0.2f32, 8usize);
    let got = ball_query(&pts, pts.len(), &centres, r, k);
    assert_eq!(got.len(), centres.len() * k);
    for (ci, c) in centres.iter().enumerate() {
        let inside: Vec<usize> = (0..pts.len())
            .filter(|&j| d2(&pts[j], c) <= r * r)
            .collect();
        let mut want: Vec<usize> = inside.iter().copied().take(k).collect();
        while want.len() < k {
            want.push(inside[0]);
        }
        assert_eq!(&got[ci * k..(ci + 1) * k], &want[..], "centre {ci}");
    }
}

#[test]
fn when_ball_is_empty_expect_nearest_point() {
    let pts = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let got = ball_query(&pts, 2, &[[0.9, 0.0, 0.0]], 0.01, 3);
    assert_eq!(got, vec![1, 1, 1]);
}

#[test]
fn when_three_nn_expect_brute_force_neighbours_and_normalised_weights() {
    let targets = cloud(100, 2);
    let sources = cloud(30, 3);
    let (idx, w) = three_nn(&targets, &sources);
    for (t, p) in targets.iter().enumerate() {
        let mut order: Vec<usize> = (0..sources.len()).collect();
        order.sort_by(|&a, &b| d2(p, &sources[a]).total_cmp(&d2(p, &sources[b])));
        assert_eq!(&idx[t * 3..t * 3 + 3], &order[..3], "target {t}");
        let inv: Vec<f32> = order[..3]
            .iter()
            .map(|&j| 1.0 / (d2(p, &sources[j]).sqrt() + 1e-8))
            .collect();
        let s: f32 = inv.iter().sum();
        for i in 0..3 {
            assert!((w[t * 3 + i] - inv[i] / s).abs() < 1e-5);
        }
        assert!((w[t * 3..t * 3 + 3].iter().sum::<f32>() - 1.0).abs() < 1e-5);
    }
}

#[test]
fn when_fewer_points_than_centroids_expect_cycled_indices() {
    let pts = cloud(10, 4);
    let idx = sample_centroids(&pts, 5, 12);
    assert_eq!(idx.len(), 12);
    assert!(idx.iter().all(|&i| i < 5));
    let mut first: Vec<usize> = idx[..5].to_vec();
    first.sort();
    assert_eq!(first, vec![0, 1, 2, 3, 4]);
}

#[test]
fn when_centroids_sampled_expect_farthest_point_order() {
    let pts = cloud(200, 5);
    let idx = sample_centroids(&pts, 200, 10);
    // Brute-force FPS from index 0.
    let mut chosen = vec![0usize];
    let mut best: Vec<f32> = pts.iter().map(|p| d2(p, &pts[0])).collect();
    while chosen.len() < 10 {
        let (j, _) = best
            .iter()
            .enumerate()
            .fold((0, -1.0f32), |a, (j, &d)| if d > a.1 { (j, d) } else { a });
        chosen.push(j);
        for (i, p) in pts.iter().enumerate() {
            best[i] = best[i].min(d2(p, &pts[j]));
        }
    }
    assert_eq!(idx, chosen);
}

#[test]
fn when_geometry_built_expect_sizes_and_indices_in_range() {
    let cfg = ModelConfig::default();
    let pts = cloud(cfg.num_points, 6);
    let g = CloudGeometry::build(&pts, 1000, &cfg);
    let (m1, m2) = (cfg.level1_points(), cfg.level2_points());
    assert_eq!((m1, m2), (240, 60));
    assert_eq!(g.sa1_group.len(), m1 * cfg.sa1.neighbours);
    assert!(g.sa1_group.iter().all(|&j| j < 1000));
    assert_eq!(g.sa2_group.len(), m2 * cfg.sa2.neighbours);
    assert!(g.sa2_group.iter().all(|&j| j < m1));
    assert_eq!(g.fp1_index.len(), cfg.num_points * 3);
    assert!(g.fp1_index.iter().all(|&j| j < m1));
    assert!(g.fp2_index.iter().all(|&j| j < m2));
    for (gi, &j) in g.sa1_group.iter().enumerate() {
        let c = g.level1_xyz[gi / cfg.sa1.neighbours];
        let r = g.sa1_rel_m[gi];
        for k in 0..3 {
            assert!((pts[j][k] - c[k] - r[k]).abs() < 1e-6);
        }
        assert!(d2(&pts[j], &c) <= cfg.sa1.radius_m.powi(2) + 1e-6);
    }
}

/// The scalar ball query and 3-NN with the arithmetic of the vectorised ones (`a − b` per axis,
/// squares summed x, y, z), so that their results must agree bit for bit: the shipped weights
/// were trained on the geometry these define.
fn dist2_ref(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

fn ball_query_ref(pts: &[[f32; 3]], centres: &[[f32; 3]], r: f32, k: usize) -> Vec<usize> {
    let mut out = Vec::new();
    for c in centres {
        let mut found: Vec<usize> = (0..pts.len())
            .filter(|&j| dist2_ref(&pts[j], c) <= r * r)
            .take(k)
            .collect();
        if found.is_empty() {
            found.push(
                (0..pts.len())
                    .min_by(|&a, &b| dist2_ref(&pts[a], c).total_cmp(&dist2_ref(&pts[b], c)))
                    .unwrap(),
            );
        }
        while found.len() < k {
            found.push(found[0]);
        }
        out.extend(found);
    }
    out
}

fn three_nn_ref(targets: &[[f32; 3]], sources: &[[f32; 3]]) -> (Vec<usize>, Vec<f32>) {
    let (mut idx, mut w) = (Vec::new(), Vec::new());
    for t in targets {
        let mut order: Vec<usize> = (0..sources.len()).collect();
        // Stable sort: ties keep the lower index.
        order.sort_by(|&a, &b| dist2_ref(t, &sources[a]).total_cmp(&dist2_ref(t, &sources[b])));
        let recip: Vec<f32> = order[..3]
            .iter()
            .map(|&j| 1.0 / (dist2_ref(t, &sources[j]).sqrt() + 1e-8))
            .collect();
        let total: f32 = recip.iter().sum();
        for i in 0..3 {
            idx.push(order[i]);
            w.push(recip[i] / total);
        }
    }
    (idx, w)
}

#[test]
fn when_a_full_cloud_is_queried_expect_the_scalar_reference_bit_for_bit() {
    let cfg = ModelConfig::default();
    // A cloud of the network's size with a dense clump, so that some balls fill early and others
    // scan every point.
    let mut pts = cloud(cfg.num_points, 7);
    for p in pts.iter_mut().take(300) {
        *p = [p[0] * 0.1, p[1] * 0.1, p[2] * 0.1];
    }
    let centres: Vec<[f32; 3]> = pts.iter().step_by(5).copied().collect();
    for (r, k) in [(cfg.sa1.radius_m, cfg.sa1.neighbours), (0.02, 32), (0.5, 7)] {
        assert_eq!(
            ball_query(&pts, pts.len(), &centres, r, k),
            ball_query_ref(&pts, &centres, r, k),
            "radius {r}, k {k}"
        );
    }
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    // Every centre twice (ties broken by index), and fewer sources than the vector lanes.
    let doubled: Vec<[f32; 3]> = centres.iter().chain(&centres).copied().collect();
    for sources in [&centres[..], &doubled[..], &centres[..5], &centres[..3]] {
        let (idx, w) = three_nn(&pts, sources);
        let (want_idx, want_w) = three_nn_ref(&pts, sources);
        assert_eq!(idx, want_idx, "{} sources", sources.len());
        assert_eq!(bits(&w), bits(&want_w), "{} sources", sources.len());
    }
}
