//! Farthest point sampling (FPS), exact and accelerated by a uniform grid of cells.
//!
//! Plain FPS keeps, for every point, the squared distance to the nearest chosen point and picks the
//! point where that distance is largest; each pick costs one pass over all points. Here the points
//! are bucketed into cells with a bounding box and the largest distance of each cell. A new centre
//! can only lower a point's distance if it is closer than that distance, so a cell whose box is at
//! least its largest distance away from the centre is skipped whole. Skipped cells are exact: the
//! result is the same index sequence as the plain scan (same f32 arithmetic, ties to the lowest
//! index), which [`farthest_point_sampling_reference`] computes for the tests.

/// Points per cell the grid aims for.
const POINTS_PER_CELL: usize = 64;

/// Farthest point sampling: `n` indices into `points`, the first one `start` (clamped to the last
/// point). Returns all indices in order when there are at most `n` points.
///
/// Distances are compared in f32; among equal distances the lowest index wins.
pub fn farthest_point_sampling(points: &[[f64; 3]], n: usize, start: usize) -> Vec<usize> {
    let len = points.len();
    if len <= n {
        return (0..len).collect();
    }
    let grid = Grid::new(points);
    grid.sample(n, start.min(len - 1))
}

/// Plain O(n · len) farthest point sampling with the same arithmetic and tie rule as
/// [`farthest_point_sampling`] (the reference the grid version is tested against).
pub fn farthest_point_sampling_reference(
    points: &[[f64; 3]],
    n: usize,
    start: usize,
) -> Vec<usize> {
    let len = points.len();
    if len <= n {
        return (0..len).collect();
    }
    let p32: Vec<[f32; 3]> = points
        .iter()
        .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
        .collect();
    let mut dist = vec![f32::INFINITY; len];
    let mut chosen = Vec::with_capacity(n);
    let mut cur = start.min(len - 1);
    for _ in 0..n {
        chosen.push(cur);
        let c = p32[cur];
        let (mut best, mut best_d) = (0usize, f32::NEG_INFINITY);
        for i in 0..len {
            let d = sq_dist(&p32[i], &c);
            if d < dist[i] {
                dist[i] = d;
            }
            if dist[i] > best_d {
                best_d = dist[i];
                best = i;
            }
        }
        cur = best;
    }
    chosen
}

#[inline(always)]
fn sq_dist(a: &[f32; 3], c: &[f32; 3]) -> f32 {
    (a[0] - c[0]) * (a[0] - c[0]) + (a[1] - c[1]) * (a[1] - c[1]) + (a[2] - c[2]) * (a[2] - c[2])
}

/// Points sorted by cell, with per-cell ranges, boxes and running maxima.
struct Grid {
    /// Point coordinates in cell order.
    p: Vec<[f32; 3]>,
    /// Original index of each point in cell order.
    index: Vec<u32>,
    /// Cell `c` holds positions `start[c]..start[c + 1]`.
    start: Vec<usize>,
    /// Lower and upper corner of each cell's points.
    lo: Vec<[f32; 3]>,
    hi: Vec<[f32; 3]>,
}

impl Grid {
    fn new(points: &[[f64; 3]]) -> Grid {
        let len = points.len();
        let p32: Vec<[f32; 3]> = points
            .iter()
            .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
            .collect();
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in &p32 {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        // Cubic cells of about POINTS_PER_CELL points each: the larger of the side that spreads
        // the points over the volume and the side that spreads them over the two largest extents
        // (a depth image is a surface), so neither a flat nor a solid cloud gets too many cells.
        let target_cells = (len / POINTS_PER_CELL).max(1) as f32;
        let ext: [f32; 3] = std::array::from_fn(|a| (hi[a] - lo[a]).max(1e-6));
        let mut sorted = ext;
        sorted.sort_by(|a, b| b.total_cmp(a));
        let volume_side = (ext[0] * ext[1] * ext[2] / target_cells).cbrt();
        let surface_side = (sorted[0] * sorted[1] / target_cells).sqrt();
        let side = volume_side.max(surface_side).max(1e-6);
        let dims: [usize; 3] =
            std::array::from_fn(|a| ((ext[a] / side).ceil() as usize).clamp(1, 64));
        let cell_of = |p: &[f32; 3]| -> usize {
            let mut c = [0usize; 3];
            for a in 0..3 {
                let f = (p[a] - lo[a]) / ext[a] * dims[a] as f32;
                c[a] = (f.max(0.0) as usize).min(dims[a] - 1);
            }
            (c[2] * dims[1] + c[1]) * dims[0] + c[0]
        };
        let ncell = dims[0] * dims[1] * dims[2];
        let cells: Vec<usize> = p32.iter().map(cell_of).collect();
        let mut count = vec![0usize; ncell + 1];
        for &c in &cells {
            count[c + 1] += 1;
        }
        for c in 0..ncell {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut p = vec![[0.0f32; 3]; len];
        let mut index = vec![0u32; len];
        for (i, &c) in cells.iter().enumerate() {
            p[fill[c]] = p32[i];
            index[fill[c]] = i as u32;
            fill[c] += 1;
        }
        // Drop empty cells.
        let mut start = vec![0usize];
        let mut clo = Vec::new();
        let mut chi = Vec::new();
        for c in 0..ncell {
            let (a, b) = (count[c], count[c + 1]);
            if a == b {
                continue;
            }
            let mut l = [f32::INFINITY; 3];
            let mut h = [f32::NEG_INFINITY; 3];
            for q in &p[a..b] {
                for k in 0..3 {
                    l[k] = l[k].min(q[k]);
                    h[k] = h[k].max(q[k]);
                }
            }
            start.push(b);
            clo.push(l);
            chi.push(h);
        }
        Grid {
            p,
            index,
            start,
            lo: clo,
            hi: chi,
        }
    }

    fn sample(&self, n: usize, first: usize) -> Vec<usize> {
        let len = self.p.len();
        let ncell = self.lo.len();
        let mut dist = vec![f32::INFINITY; len];
        // Largest distance in each cell and the lowest original index that has it.
        let mut cell_max = vec![f32::INFINITY; ncell];
        let mut cell_arg = vec![u32::MAX; ncell];
        let mut pos_of = vec![0usize; len];
        for (pos, &i) in self.index.iter().enumerate() {
            pos_of[i as usize] = pos;
        }
        let mut chosen = Vec::with_capacity(n);
        let mut cur = first;
        for _ in 0..n {
            chosen.push(cur);
            let c = self.p[pos_of[cur]];
            for k in 0..ncell {
                // Squared distance from the centre to the cell's box: a lower bound for its points.
                let (l, h) = (&self.lo[k], &self.hi[k]);
                let mut lb = 0.0f32;
                for a in 0..3 {
                    let d = (l[a] - c[a]).max(0.0) + (c[a] - h[a]).max(0.0);
                    lb += d * d;
                }
                if lb > cell_max[k] {
                    continue;
                }
                let (a, b) = (self.start[k], self.start[k + 1]);
                let (mut m, mut arg) = (f32::NEG_INFINITY, u32::MAX);
                for pos in a..b {
                    let d = sq_dist(&self.p[pos], &c);
                    let dp = &mut dist[pos];
                    if d < *dp {
                        *dp = d;
                    }
                    let idx = self.index[pos];
                    if *dp > m || (*dp == m && idx < arg) {
                        m = *dp;
                        arg = idx;
                    }
                }
                cell_max[k] = m;
                cell_arg[k] = arg;
            }
            let (mut best_d, mut best) = (f32::NEG_INFINITY, u32::MAX);
            for k in 0..ncell {
                if cell_max[k] > best_d || (cell_max[k] == best_d && cell_arg[k] < best) {
                    best_d = cell_max[k];
                    best = cell_arg[k];
                }
            }
            cur = best as usize;
        }
        chosen
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn cloud(seed: u64, len: usize, flat: bool) -> Vec<[f64; 3]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..len)
            .map(|_| {
                [
                    rng.random_range(-0.4..0.4),
                    rng.random_range(-0.3..0.3),
                    if flat {
                        0.1
                    } else {
                        rng.random_range(0.0..0.9)
                    },
                ]
            })
            .collect()
    }

    #[test]
    fn when_grid_sampling_expect_same_indices_as_plain_scan() {
        for (seed, len, n, flat) in [
            (1, 5000, 512, false),
            (2, 3000, 1000, true),
            (3, 700, 699, false),
            (4, 20000, 2048, false),
        ] {
            let pts = cloud(seed, len, flat);
            let start = (seed as usize * 97) % len;
            assert_eq!(
                farthest_point_sampling(&pts, n, start),
                farthest_point_sampling_reference(&pts, n, start),
                "seed {seed}, {len} points, {n} samples"
            );
        }
    }

    #[test]
    fn when_points_repeat_expect_lowest_index_on_ties() {
        // Four copies of two points: after the first pick the other point wins; then every
        // distance is zero and the lowest index (0) wins each tie.
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]].repeat(4);
        let got = farthest_point_sampling(&pts, 4, 0);
        assert_eq!(got, farthest_point_sampling_reference(&pts, 4, 0));
        assert_eq!(got, vec![0, 1, 0, 0]);
    }

    #[test]
    fn when_fewer_points_than_requested_expect_all_in_order() {
        let pts = cloud(5, 10, false);
        assert_eq!(
            farthest_point_sampling(&pts, 64, 3),
            (0..10).collect::<Vec<_>>()
        );
    }
}
