//! Synthetic labelled clouds with analytic labels: a cabinet with a door rotating about a
//! vertical hinge, or with a drawer sliding out. For tests, benchmarks and smoke runs.

use rand::Rng;

use crate::cloud::{LabelledCloud, PRISMATIC, REVOLUTE};
use crate::input::CloudInput;

fn box_surface<R: Rng>(rng: &mut R, lo: [f32; 3], hi: [f32; 3], n: usize) -> Vec<[f32; 3]> {
    let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let areas = [e[1] * e[2], e[0] * e[2], e[0] * e[1]];
    let total: f32 = areas.iter().sum::<f32>() * 2.0;
    (0..n)
        .map(|_| {
            let mut t = rng.random_range(0.0..total);
            let mut face = 0;
            while face < 2 && t >= 2.0 * areas[face] {
                t -= 2.0 * areas[face];
                face += 1;
            }
            let mut p = [
                rng.random_range(lo[0]..=hi[0]),
                rng.random_range(lo[1]..=hi[1]),
                rng.random_range(lo[2]..=hi[2]),
            ];
            p[face] = if rng.random_bool(0.5) {
                lo[face]
            } else {
                hi[face]
            };
            p
        })
        .collect()
}

fn cross(a: &[f32; 3], b: &[f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn projection(p: &[f32; 3], axis: &[f32; 3], origin: &[f32; 3]) -> [f32; 3] {
    let d = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
    let along = d[0] * axis[0] + d[1] * axis[1] + d[2] * axis[2];
    [
        along * axis[0] - d[0],
        along * axis[1] - d[1],
        along * axis[2] - d[2],
    ]
}

/// A random cabinet (width 0.3–0.8 m) with `n` points: a door (`prismatic == false`) opened by a
/// random angle about its hinge, or a drawer pulled out. Yawed and placed at random.
pub fn cabinet<R: Rng>(rng: &mut R, n: usize, prismatic: bool) -> LabelledCloud {
    let w = rng.random_range(0.3f32..0.8);
    let d = rng.random_range(0.25f32..0.5);
    let h = rng.random_range(0.3f32..0.9);
    let n_part = n / 3;
    let body = box_surface(rng, [0.0, 0.0, 0.0], [d, w, h], n - n_part);
    let (part, axis, origin): (Vec<[f32; 3]>, [f32; 3], [f32; 3]) = if prismatic {
        let out = rng.random_range(0.0f32..0.25);
        let (z0, z1) = (0.5 * h, 0.8 * h);
        let pts = box_surface(
            rng,
            [d + out - 0.2, 0.05 * w, z0],
            [d + out, 0.95 * w, z1],
            n_part,
        );
        let mut c = [0f32; 3];
        for p in &pts {
            for k in 0..3 {
                c[k] += p[k] / pts.len() as f32;
            }
        }
        (pts, [1.0, 0.0, 0.0], c)
    } else {
        // Hinge at (d, 0) along z; the door opens by rotating towards −x about +z … the panel
        // lies along +y when closed.
        let angle = rng.random_range(0.0f32..1.2);
        let pts = box_surface(rng, [0.0, 0.0, 0.0], [0.02, w, h], n_part);
        let (s, c) = angle.sin_cos();
        let pts = pts
            .iter()
            .map(|p| [d + c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]])
            .collect();
        (pts, [0.0, 0.0, -1.0], [d, 0.0, 0.0])
    };
    // Flow: revolute ω × (p − v) scaled by the largest on the part; prismatic ω.
    let raw: Vec<[f32; 3]> = part
        .iter()
        .map(|p| {
            if prismatic {
                axis
            } else {
                cross(
                    &axis,
                    &[p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]],
                )
            }
        })
        .collect();
    let max = raw
        .iter()
        .map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
        .fold(1e-9f32, f32::max);
    let mut points = body.clone();
    let mut mask = vec![false; body.len()];
    let mut flow = vec![[0.0; 3]; body.len()];
    let mut proj = vec![[0.0; 3]; body.len()];
    for (p, f) in part.iter().zip(&raw) {
        points.push(*p);
        mask.push(true);
        flow.push([f[0] / max, f[1] / max, f[2] / max]);
        proj.push(projection(p, &axis, &origin));
    }
    // Shuffle so the part is not a contiguous block.
    for i in (1..points.len()).rev() {
        let j = rng.random_range(0..=i);
        points.swap(i, j);
        mask.swap(i, j);
        flow.swap(i, j);
        proj.swap(i, j);
    }
    let mut cloud = LabelledCloud {
        input: CloudInput {
            points,
            mask,
            num_valid: n,
        },
        flow,
        projection: proj,
        joint_type: if prismatic { PRISMATIC } else { REVOLUTE },
        axis,
        origin_m: origin,
        camera_m: [-2.0, 0.0, 1.0],
    };
    let yaw = rng.random_range(-3.1f32..3.1);
    crate::augment::rotate_z(&mut cloud, yaw, [0.0; 3]);
    let shift = [
        rng.random_range(-1.0f32..1.0),
        rng.random_range(-1.0f32..1.0),
        0.3,
    ];
    for p in &mut cloud.input.points {
        for k in 0..3 {
            p[k] += shift[k];
        }
    }
    for k in 0..3 {
        cloud.origin_m[k] += shift[k];
        cloud.camera_m[k] += shift[k];
    }
    cloud
}
