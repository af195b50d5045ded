//! Cheap training augmentation: a rotation about the vertical axis through the cloud's centre,
//! a roll about the camera's line of sight, a tilt of prismatic parts' slides towards the
//! vertical, a resize of the object (uniform, and a stretch along the joint axis), and a small
//! uniform jitter of the points. Labels rotate with the points.
//!
//! Any rigid rotation of a partial cloud is what a camera moved by that rotation would see, so
//! these rotations keep the clouds physical. The yaw turns the object under the camera; the view
//! roll turns the scene about the line from the camera to the cloud's centre, so a side-hinged
//! door becomes a drop-down or lift-up one and a sideways slide becomes a vertical one while the
//! same surfaces stay in view. A drawer's slide points at the camera, so the roll leaves it where
//! it is; the slide tilt turns the scene about the horizontal line across the slide, so a drawer
//! pulled towards the camera becomes a panel lifted upwards (the camera rising with it).
//!
//! The resize is an affine map of the whole scene, camera included, about the cloud's centre, so
//! what the moved camera sees of the resized object is exactly the resized cloud (affine maps
//! keep lines of sight straight). It scales every length by s and the lengths along the joint
//! axis by a further factor a: a door becomes taller or shorter, a drawer deeper or shallower. The
//! labels stay exact: the flow is ω × (p − v) normalised over the part (revolute) or ±ω
//! (prismatic), unchanged by this map; the projection is perpendicular to ω and scales by s.

use rand::Rng;

use crate::cloud::LabelledCloud;

/// Rotation matrix of `angle_rad` about the unit vector `axis` (Rodrigues).
pub(crate) fn rotation(axis: [f32; 3], angle_rad: f32) -> [[f32; 3]; 3] {
    let (s, c) = angle_rad.sin_cos();
    let t = 1.0 - c;
    let [x, y, z] = axis;
    [
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
    ]
}

pub(crate) fn apply(r: &[[f32; 3]; 3], v: &[f32; 3]) -> [f32; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    ]
}

/// Rotate the cloud by `angle_rad` about the line through `centre_m` along the unit vector
/// `axis`: points, the joint origin and the camera move; flow, projection and the joint axis
/// rotate.
pub fn rotate_about(cloud: &mut LabelledCloud, axis: [f32; 3], angle_rad: f32, centre_m: [f32; 3]) {
    let r = rotation(axis, angle_rad);
    let about = |p: &[f32; 3]| {
        let q = apply(
            &r,
            &[p[0] - centre_m[0], p[1] - centre_m[1], p[2] - centre_m[2]],
        );
        [q[0] + centre_m[0], q[1] + centre_m[1], q[2] + centre_m[2]]
    };
    for p in &mut cloud.input.points {
        *p = about(p);
    }
    cloud.origin_m = about(&cloud.origin_m);
    cloud.camera_m = about(&cloud.camera_m);
    for f in cloud.flow.iter_mut().chain(cloud.projection.iter_mut()) {
        *f = apply(&r, f);
    }
    cloud.axis = apply(&r, &cloud.axis);
}

/// Rotate the cloud by `angle_rad` about the z axis through `centre_m`.
pub fn rotate_z(cloud: &mut LabelledCloud, angle_rad: f32, centre_m: [f32; 3]) {
    rotate_about(cloud, [0.0, 0.0, 1.0], angle_rad, centre_m);
}

/// Tilt the slide `axis` of the cloud upwards by `angle_rad` (clamped at the vertical), about the
/// horizontal line through `centre_m` across it. A vertical slide, or one within 1e-3 of it, is
/// left as it is.
pub fn tilt_slide(cloud: &mut LabelledCloud, angle_rad: f32, centre_m: [f32; 3]) {
    let [x, y, z] = cloud.axis;
    // axis × ẑ: horizontal, across the slide; a positive turn about it lifts the slide.
    let h = (x * x + y * y).sqrt();
    if h < 1e-3 {
        return;
    }
    let elevation = z.atan2(h);
    let angle = angle_rad.min(std::f32::consts::FRAC_PI_2 - elevation);
    rotate_about(cloud, [y / h, -x / h, 0.0], angle, centre_m);
}

/// Augmentation settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AugmentConfig {
    /// Largest rotation about z either way [rad] (π: any heading).
    pub max_yaw_rad: f32,
    /// Largest roll about the camera's line of sight either way [rad] (0: off).
    #[serde(default)]
    pub max_view_roll_rad: f32,
    /// Probability that a cloud is rolled at all (1: every cloud).
    #[serde(default = "always")]
    pub view_roll_probability: f32,
    /// Largest upward tilt of a prismatic part's slide [rad] (0: off). The tilt is uniform in
    /// [0, this], about the horizontal line through the centre across the slide.
    #[serde(default)]
    pub max_slide_tilt_rad: f32,
    /// Probability that a prismatic cloud's slide is tilted (revolute clouds never are).
    #[serde(default)]
    pub slide_tilt_probability: f32,
    /// Largest uniform scale factor of the scene either way [1] (1: off): the factor is
    /// log-uniform in [1/this, this].
    #[serde(default = "always")]
    pub max_scale: f32,
    /// Largest further stretch along the joint axis either way [1] (1: off), log-uniform in
    /// [1/this, this].
    #[serde(default = "always")]
    pub max_axis_stretch: f32,
    /// Half-width of the uniform per-coordinate jitter [m] (labels are left as they are).
    pub jitter_m: f32,
}

fn always() -> f32 {
    1.0
}

/// Resize the scene about `centre_m`: every length scales by `scale`, and the component along the
/// joint axis by a further `axis_stretch`. Points, the joint origin and the camera move; the
/// projection scales by `scale`; flow and axis are unchanged (see the module notes).
pub fn resize(cloud: &mut LabelledCloud, scale: f32, axis_stretch: f32, centre_m: [f32; 3]) {
    let w = cloud.axis;
    let map = |p: &[f32; 3]| {
        let d = [p[0] - centre_m[0], p[1] - centre_m[1], p[2] - centre_m[2]];
        let along = (axis_stretch - 1.0) * (d[0] * w[0] + d[1] * w[1] + d[2] * w[2]);
        [
            centre_m[0] + scale * (d[0] + along * w[0]),
            centre_m[1] + scale * (d[1] + along * w[1]),
            centre_m[2] + scale * (d[2] + along * w[2]),
        ]
    };
    for p in &mut cloud.input.points {
        *p = map(p);
    }
    cloud.origin_m = map(&cloud.origin_m);
    cloud.camera_m = map(&cloud.camera_m);
    for r in &mut cloud.projection {
        for x in r.iter_mut() {
            *x *= scale;
        }
    }
}

/// A log-uniform factor in [1/max, max]; no draw when `max` is 1 (off).
fn log_uniform<R: Rng>(max: f32, rng: &mut R) -> f32 {
    if max > 1.0 {
        let l = max.ln();
        rng.random_range(-l..=l).exp()
    } else {
        1.0
    }
}

impl Default for AugmentConfig {
    fn default() -> Self {
        AugmentConfig {
            max_yaw_rad: std::f32::consts::PI,
            // Off by default (the shipped weights use 180° on 40 % of the clouds: the crate README
            // gives the measured effect of each setting).
            max_view_roll_rad: 0.0,
            view_roll_probability: 1.0,
            max_slide_tilt_rad: 0.0,
            slide_tilt_probability: 0.0,
            max_scale: 1.0,
            max_axis_stretch: 1.0,
            jitter_m: 0.002,
        }
    }
}

/// Mean of the first `num_valid` points.
fn centre(cloud: &LabelledCloud) -> [f32; 3] {
    let valid = cloud
        .input
        .num_valid
        .clamp(1, cloud.input.points.len().max(1));
    let mut c = [0f32; 3];
    for p in cloud.input.points.iter().take(valid) {
        for k in 0..3 {
            c[k] += p[k] / valid as f32;
        }
    }
    c
}

/// A randomly rotated and jittered copy.
pub fn augment<R: Rng>(cloud: &LabelledCloud, cfg: &AugmentConfig, rng: &mut R) -> LabelledCloud {
    let mut out = cloud.clone();
    let c = centre(&out);
    if cfg.max_yaw_rad > 0.0 {
        let yaw = rng.random_range(-cfg.max_yaw_rad..=cfg.max_yaw_rad);
        rotate_z(&mut out, yaw, c);
    }
    // No draw at probability 1, so such runs keep the random stream of the roll-only recipe.
    let rolled = cfg.view_roll_probability >= 1.0
        || (cfg.view_roll_probability > 0.0 && rng.random::<f32>() < cfg.view_roll_probability);
    if cfg.max_view_roll_rad > 0.0 && rolled {
        let d = [
            c[0] - out.camera_m[0],
            c[1] - out.camera_m[1],
            c[2] - out.camera_m[2],
        ];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let roll = rng.random_range(-cfg.max_view_roll_rad..=cfg.max_view_roll_rad);
        if n > 1e-6 {
            rotate_about(&mut out, [d[0] / n, d[1] / n, d[2] / n], roll, c);
        }
    }
    // Drawn only when the tilt is on and the part slides, so other runs keep their random stream.
    if cfg.max_slide_tilt_rad > 0.0
        && cfg.slide_tilt_probability > 0.0
        && out.joint_type == crate::cloud::PRISMATIC
        && rng.random::<f32>() < cfg.slide_tilt_probability
    {
        let tilt = rng.random_range(0.0..=cfg.max_slide_tilt_rad);
        tilt_slide(&mut out, tilt, c);
    }
    // Drawn only when on, so other recipes keep their random stream.
    let scale = log_uniform(cfg.max_scale, rng);
    let stretch = log_uniform(cfg.max_axis_stretch, rng);
    if scale != 1.0 || stretch != 1.0 {
        resize(&mut out, scale, stretch, c);
    }
    if cfg.jitter_m > 0.0 {
        for p in &mut out.input.points {
            for x in p.iter_mut() {
                *x += rng.random_range(-cfg.jitter_m..=cfg.jitter_m);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::CloudInput;

    fn cloud() -> LabelledCloud {
        LabelledCloud {
            input: CloudInput {
                points: vec![[1.0, 0.0, 0.0], [1.0, 0.2, 0.1], [0.8, 0.0, 0.3]],
                mask: vec![true, true, false],
                num_valid: 3,
            },
            flow: vec![[0.0, 1.0, 0.0], [0.0, 0.6, 0.0], [0.0; 3]],
            projection: vec![[-0.1, 0.0, 0.0], [-0.1, 0.0, 0.0], [0.0; 3]],
            joint_type: crate::cloud::REVOLUTE,
            axis: [0.0, 0.0, 1.0],
            origin_m: [0.9, 0.0, 0.0],
            camera_m: [-1.0, 0.0, 0.5],
        }
    }

    fn dot(a: &[f32; 3], b: &[f32; 3]) -> f32 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    #[test]
    fn when_rolled_about_the_view_expect_the_line_of_sight_and_the_geometry_kept() {
        use rand::SeedableRng;
        let before = cloud();
        let c = centre(&before);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let cfg = AugmentConfig {
            max_yaw_rad: 0.0,
            max_view_roll_rad: 3.0,
            view_roll_probability: 1.0,
            jitter_m: 0.0,
            ..AugmentConfig::default()
        };
        let after = augment(&before, &cfg, &mut rng);
        assert!(after.axis != before.axis, "a roll happened");
        // The camera stays on its line of sight through the centre.
        let los = |cl: &LabelledCloud| {
            let d = [
                c[0] - cl.camera_m[0],
                c[1] - cl.camera_m[1],
                c[2] - cl.camera_m[2],
            ];
            let n = dot(&d, &d).sqrt();
            [d[0] / n, d[1] / n, d[2] / n]
        };
        assert!((dot(&los(&before), &los(&after)) - 1.0).abs() < 1e-5);
        // Rigid: distances to the joint origin, label lengths and the flow ⟂ axis relation hold.
        for i in 0..3 {
            let dist = |cl: &LabelledCloud| {
                let p = cl.input.points[i];
                let o = cl.origin_m;
                ((p[0] - o[0]).powi(2) + (p[1] - o[1]).powi(2) + (p[2] - o[2]).powi(2)).sqrt()
            };
            assert!((dist(&before) - dist(&after)).abs() < 1e-5);
            assert!(
                (dot(&before.flow[i], &before.flow[i]) - dot(&after.flow[i], &after.flow[i])).abs()
                    < 1e-6
            );
            assert!(dot(&after.flow[i], &after.axis).abs() < 1e-5);
        }
    }

    #[test]
    fn when_the_roll_probability_is_partial_expect_some_clouds_rolled_and_the_rest_upright() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let upright = |p: f32, rng: &mut rand_chacha::ChaCha8Rng| {
            let cfg = AugmentConfig {
                max_yaw_rad: std::f32::consts::PI,
                max_view_roll_rad: std::f32::consts::FRAC_PI_2,
                view_roll_probability: p,
                jitter_m: 0.0,
                ..AugmentConfig::default()
            };
            // The hinge is vertical: a yaw keeps it so, a roll tilts it.
            (0..200)
                .filter(|_| (augment(&cloud(), &cfg, rng).axis[2] - 1.0).abs() < 1e-5)
                .count()
        };
        assert_eq!(upright(0.0, &mut rng), 200);
        let some = upright(0.4, &mut rng);
        assert!(
            (90..=150).contains(&some),
            "{some} of 200 upright at p = 0.4"
        );
        assert!(upright(1.0, &mut rng) < 5);
    }

    #[test]
    fn when_rolled_a_quarter_turn_expect_a_vertical_hinge_to_lie_flat() {
        let mut c = cloud();
        c.camera_m = [-1.0, 0.0, 0.0];
        let centre_m = [0.0, 0.0, 0.0];
        rotate_about(
            &mut c,
            [1.0, 0.0, 0.0],
            std::f32::consts::FRAC_PI_2,
            centre_m,
        );
        assert!(c.axis[2].abs() < 1e-6, "axis {:?}", c.axis);
        assert!((c.axis[1].abs() - 1.0).abs() < 1e-6, "axis {:?}", c.axis);
        let d = [c.camera_m[0] + 1.0, c.camera_m[1], c.camera_m[2]];
        assert!(dot(&d, &d) < 1e-10, "camera {:?}", c.camera_m);
    }

    /// A drawer pulled along −x towards a camera at −x, raised 0.5 m.
    fn drawer() -> LabelledCloud {
        let mut c = cloud();
        c.joint_type = crate::cloud::PRISMATIC;
        c.axis = [-1.0, 0.0, 0.0];
        c.flow = vec![[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0; 3]];
        c.projection = vec![[0.0; 3]; 3];
        c
    }

    #[test]
    fn when_a_drawer_is_tilted_a_quarter_turn_expect_a_vertical_lift_seen_from_above() {
        let mut c = drawer();
        let centre_m = centre(&c);
        tilt_slide(&mut c, std::f32::consts::FRAC_PI_2, centre_m);
        assert!((c.axis[2] - 1.0).abs() < 1e-6, "axis {:?}", c.axis);
        for i in 0..2 {
            assert!((c.flow[i][2] - 1.0).abs() < 1e-6, "flow {:?}", c.flow[i]);
            assert_eq!(c.projection[i], [0.0; 3]);
        }
        // The camera (in front, 0.5 m up) turns with the scene: it ends above the part.
        assert!(c.camera_m[2] > centre_m[2] + 1.0, "camera {:?}", c.camera_m);
        // A further tilt stops at the vertical instead of tipping the slide over.
        tilt_slide(&mut c, 0.5, centre_m);
        assert!((c.axis[2] - 1.0).abs() < 1e-6, "axis {:?}", c.axis);
    }

    #[test]
    fn when_the_slide_tilt_is_on_expect_only_prismatic_clouds_tilted_upwards() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let cfg = AugmentConfig {
            max_yaw_rad: std::f32::consts::PI,
            max_slide_tilt_rad: std::f32::consts::FRAC_PI_2,
            slide_tilt_probability: 0.5,
            jitter_m: 0.0,
            ..AugmentConfig::default()
        };
        let mut tilted = 0;
        for _ in 0..200 {
            let r = augment(&drawer(), &cfg, &mut rng);
            assert!(r.axis[2] >= -1e-6, "a slide tilted downwards: {:?}", r.axis);
            if r.axis[2] > 1e-4 {
                tilted += 1;
            }
            // Still a rigid motion of the labels: every flow is the slide direction.
            for i in 0..2 {
                let d = dot(&r.flow[i], &r.axis);
                assert!(
                    (d - 1.0).abs() < 1e-5,
                    "flow {:?} axis {:?}",
                    r.flow[i],
                    r.axis
                );
            }
            // A revolute cloud's vertical hinge is never tilted.
            let door = augment(&cloud(), &cfg, &mut rng);
            assert!(
                (door.axis[2] - 1.0).abs() < 1e-5,
                "door axis {:?}",
                door.axis
            );
        }
        assert!(
            (70..=130).contains(&tilted),
            "{tilted} of 200 tilted at p = 0.5"
        );
    }

    #[test]
    fn when_the_scene_is_resized_expect_labels_that_match_the_moved_joint() {
        // A door hinged on a tilted axis: the labels recomputed from the moved joint must equal
        // the resized labels.
        let n = |v: [f32; 3]| {
            let l = dot(&v, &v).sqrt();
            [v[0] / l, v[1] / l, v[2] / l]
        };
        let w = n([0.3, -0.2, 1.0]);
        let o = [0.9, 0.1, 0.0];
        let pts = [[1.0, 0.3, 0.2], [1.2, 0.5, 0.6], [1.1, 0.2, -0.3]];
        let label = |p: [f32; 3], o: [f32; 3]| {
            let d = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
            let f = [
                w[1] * d[2] - w[2] * d[1],
                w[2] * d[0] - w[0] * d[2],
                w[0] * d[1] - w[1] * d[0],
            ];
            let a = dot(&d, &w);
            (f, [a * w[0] - d[0], a * w[1] - d[1], a * w[2] - d[2]])
        };
        let labelled = |pts: &[[f32; 3]], o: [f32; 3]| {
            let raw: Vec<_> = pts.iter().map(|p| label(*p, o)).collect();
            let max = raw
                .iter()
                .map(|(f, _)| dot(f, f).sqrt())
                .fold(0.0, f32::max);
            raw.iter()
                .map(|(f, r)| ([f[0] / max, f[1] / max, f[2] / max], *r))
                .collect::<Vec<_>>()
        };
        let lab = labelled(&pts, o);
        let mut c = LabelledCloud {
            input: CloudInput {
                points: pts.to_vec(),
                mask: vec![true; 3],
                num_valid: 3,
            },
            flow: lab.iter().map(|l| l.0).collect(),
            projection: lab.iter().map(|l| l.1).collect(),
            joint_type: crate::cloud::REVOLUTE,
            axis: w,
            origin_m: o,
            camera_m: [-1.0, 0.0, 0.5],
        };
        let centre_m = centre(&c);
        resize(&mut c, 1.3, 0.7, centre_m);
        assert_eq!(c.axis, w);
        let expect = labelled(&c.input.points, c.origin_m);
        for (i, (f, r)) in expect.iter().enumerate() {
            for k in 0..3 {
                assert!(
                    (c.flow[i][k] - f[k]).abs() < 1e-5,
                    "flow {i}: {:?} vs {f:?}",
                    c.flow[i]
                );
                assert!(
                    (c.projection[i][k] - r[k]).abs() < 1e-5,
                    "projection {i}: {:?} vs {r:?}",
                    c.projection[i]
                );
            }
        }
        // Lengths across the axis scale by 1.3; along it by 1.3 · 0.7.
        let d0 = [
            pts[1][0] - pts[0][0],
            pts[1][1] - pts[0][1],
            pts[1][2] - pts[0][2],
        ];
        let p = &c.input.points;
        let d1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
        assert!((dot(&d1, &w) - 1.3 * 0.7 * dot(&d0, &w)).abs() < 1e-5);
        // The camera moved with the scene: the midpoint of the line of sight from the camera to
        // a point lands on the line of sight between the moved camera and the moved point.
        let cam0 = [-1.0f32, 0.0, 0.5];
        let mid0 = [
            (cam0[0] + pts[0][0]) / 2.0,
            (cam0[1] + pts[0][1]) / 2.0,
            (cam0[2] + pts[0][2]) / 2.0,
        ];
        let mut on_sight = c.clone();
        on_sight.axis = w;
        on_sight.input.points = vec![mid0];
        on_sight.projection = vec![[0.0; 3]];
        resize(&mut on_sight, 1.3, 0.7, centre_m);
        for k in 0..3 {
            let m = (c.camera_m[k] + p[0][k]) / 2.0;
            assert!((on_sight.input.points[0][k] - m).abs() < 1e-5);
        }
    }

    #[test]
    fn when_the_resize_is_on_expect_factors_within_the_bounds_and_off_resizes_nothing() {
        use rand::SeedableRng;
        let cfg = AugmentConfig {
            max_yaw_rad: 0.0,
            max_scale: 1.25,
            max_axis_stretch: 1.5,
            jitter_m: 0.0,
            ..AugmentConfig::default()
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let before = cloud();
        let mut grew = 0;
        for _ in 0..200 {
            let after = augment(&before, &cfg, &mut rng);
            // The first projection is perpendicular to the vertical hinge: it scales by s only.
            let s = after.projection[0][0] / before.projection[0][0];
            assert!((1.0 / 1.25 - 1e-5..=1.25 + 1e-5).contains(&s), "scale {s}");
            if s > 1.0 {
                grew += 1;
            }
            assert_eq!(after.flow, before.flow);
        }
        assert!((70..=130).contains(&grew), "{grew} of 200 grew");
        // Off (the default): nothing is resized.
        let off = AugmentConfig {
            max_yaw_rad: 0.0,
            jitter_m: 0.0,
            ..AugmentConfig::default()
        };
        let after = augment(&before, &off, &mut rng);
        assert_eq!(after, before);
    }
}
