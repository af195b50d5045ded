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
