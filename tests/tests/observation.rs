//! Depth observation: geometry of the back-projection, robot occlusion, segmentation, sampling,
//! and the noise models.

mod common;

use flowbot_twin::config::ObjectConfig;
use flowbot_twin::observation::farthest_point_sampling;
use flowbot_twin::{SceneConfig, Segment, Twin};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn when_floor_and_closed_door_are_observed_expect_points_on_their_surfaces() {
    let mut cfg = SceneConfig::default();
    cfg.observation.include_background = true;
    cfg.observation.num_points = 100_000; // keep every point
    let ObjectConfig::Cabinet(cab) = cfg.object.clone() else {
        unreachable!()
    };
    // In the cabinet's frame the door's front face is the plane x = −depth/2 − panel − 1 mm (the
    // fronts stand 1 mm proud of the carcass).
    let door_front_x = -cab.depth_m / 2.0 - cab.panel_m - 0.001;
    let (sy, cy) = cab.pose.yaw_rad.sin_cos();
    let local_x =
        |p: &[f64; 3]| cy * (p[0] - cab.pose.position_m[0]) + sy * (p[1] - cab.pose.position_m[1]);
    let mut twin = Twin::new(&cfg).unwrap();
    let obs = twin.observe().unwrap();
    let floor: Vec<_> = obs
        .points
        .iter()
        .zip(&obs.segments)
        .filter(|(p, s)| **s == Segment::Background && p[2].abs() < 0.01)
        .collect();
    assert!(floor.len() > 1000, "{} floor points", floor.len());
    for (p, _) in &floor {
        assert!(p[2].abs() < 1e-9, "floor point at z = {:e}", p[2]);
    }
    let door: Vec<_> = obs
        .points
        .iter()
        .zip(&obs.segments)
        .filter(|(_, s)| **s == Segment::Part(0))
        .map(|(p, _)| p)
        .collect();
    assert!(door.len() > 1000);
    let on_face = door
        .iter()
        .filter(|p| (local_x(p) - door_front_x).abs() < 1e-9)
        .count();
    // Front face, the hinge-side edge (panel thickness) and the handle: nothing behind the panel.
    assert!(
        door.iter()
            .all(|p| local_x(p) <= door_front_x + cab.panel_m + 1e-9),
        "a door point lies behind the door panel"
    );
    assert!(
        on_face as f64 > 0.8 * door.len() as f64,
        "{on_face} of {} door points on the front face",
        door.len()
    );
}

#[test]
fn when_the_arm_moves_between_camera_and_door_expect_it_occludes_door_pixels() {
    let mut twin = common::twin_with_part("door");
    let before = twin.observe().unwrap();
    arm_in_front_of_door(&mut twin);
    let after = twin.observe().unwrap();
    let door = Segment::Part(0).id();
    let robot = Segment::Robot.id();
    let occluded = before
        .depth
        .segment
        .iter()
        .zip(&after.depth.segment)
        .filter(|(b, a)| **b == door && **a == robot)
        .count();
    assert!(
        occluded > 100,
        "only {occluded} door pixels became robot pixels"
    );
    assert!(
        after.segments.iter().all(|s| *s != Segment::Robot),
        "robot points must be filtered by default"
    );
}

#[test]
fn when_robot_points_are_requested_expect_them_in_the_cloud() {
    let mut cfg = SceneConfig::default();
    cfg.observation.include_robot = true;
    let mut twin = Twin::new(&cfg).unwrap();
    let obs = twin.observe().unwrap();
    assert!(obs.segments.contains(&Segment::Robot));
    assert!(
        obs.mask
            .iter()
            .zip(&obs.segments)
            .all(|(m, s)| !*m || *s == Segment::Part(0))
    );
}

#[test]
fn when_points_are_sampled_expect_n_distinct_and_well_spread_indices() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let pts: Vec<[f64; 3]> = (0..5000)
        .map(|_| {
            [
                rng.random::<f64>(),
                rng.random::<f64>(),
                rng.random::<f64>() * 0.1,
            ]
        })
        .collect();
    let idx = farthest_point_sampling(&pts, 256, 0);
    assert_eq!(idx.len(), 256);
    let mut sorted = idx.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), 256, "indices repeat");
    let min_gap = |ix: &[usize]| {
        let mut m = f64::MAX;
        for a in 0..ix.len() {
            for b in a + 1..ix.len() {
                let (p, q) = (pts[ix[a]], pts[ix[b]]);
                m = m.min(
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt(),
                );
            }
        }
        m
    };
    let random: Vec<usize> = (0..256).collect();
    assert!(
        min_gap(&idx) > 3.0 * min_gap(&random),
        "FPS is not spreading the points"
    );
    assert_eq!(
        farthest_point_sampling(&pts[..10], 256, 0),
        (0..10).collect::<Vec<_>>()
    );
}

#[test]
fn when_noise_is_enabled_expect_seeded_perturbation_and_dropout() {
    let mut cfg = SceneConfig::default();
    let clean = Twin::new(&cfg).unwrap().observe().unwrap();
    cfg.observation.noise.enabled = true;
    let a = Twin::new(&cfg).unwrap().observe().unwrap();
    let b = Twin::new(&cfg).unwrap().observe().unwrap();
    assert_eq!(
        a.depth.depth_m, b.depth.depth_m,
        "same seed must give the same noise"
    );
    let valid_clean = clean.depth.depth_m.iter().filter(|z| **z > 0.0).count();
    let valid_noisy = a.depth.depth_m.iter().filter(|z| **z > 0.0).count();
    let dropped = 1.0 - valid_noisy as f64 / valid_clean as f64;
    assert!(
        (dropped - 0.02).abs() < 0.005,
        "dropout {dropped}, configured 0.02"
    );
    let diffs: Vec<f64> = clean
        .depth
        .depth_m
        .iter()
        .zip(&a.depth.depth_m)
        .filter(|(c, n)| **c > 0.0 && **n > 0.0)
        .map(|(c, n)| *n - *c)
        .collect();
    let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    assert!(rms > 0.003 && rms < 0.01, "depth noise rms {rms} m");
    cfg.observation.seed = 99;
    let c = Twin::new(&cfg).unwrap().observe().unwrap();
    assert_ne!(
        a.depth.depth_m, c.depth.depth_m,
        "a different seed must give different noise"
    );
}

/// Put the gripper on the camera's line of sight to the middle of the door, 20 cm in front of it
/// and pointing at it: it hides the door's centre from the camera.
fn arm_in_front_of_door(twin: &mut Twin) {
    let robot = twin.robot().clone();
    let mut ik = flowbot_controller::ik::IkSolver::new(
        robot.chain.clone(),
        &robot.limits,
        twin.arm_qpos(),
        Default::default(),
    );
    let obs = twin.observe().unwrap();
    let door: Vec<nalgebra::Vector3<f64>> = obs
        .points
        .iter()
        .zip(&obs.mask)
        .filter(|(_, m)| **m)
        .map(|(p, _)| nalgebra::Vector3::from(*p))
        .collect();
    assert!(door.len() > 100);
    let centre = door.iter().sum::<nalgebra::Vector3<f64>>() / door.len() as f64;
    let camera = nalgebra::Vector3::from(obs.camera_position);
    let view = (centre - camera).normalize();
    let position = centre - view * 0.2;
    // Approach axis (grasp-site z) along the line of sight.
    let rotation = nalgebra::UnitQuaternion::face_towards(&view, &nalgebra::Vector3::z());
    let target = nalgebra::Isometry3::from_parts(nalgebra::Translation3::from(position), rotation);
    let q = ik
        .solve(&target, &twin.arm_qpos())
        .expect("pose in front of the door is reachable");
    twin.set_arm_qpos(&q).unwrap();
}

/// The arm in front of the door (it occludes part of it) and the door a fifth open.
fn posed_twin(cfg: &SceneConfig) -> Twin {
    let mut twin = Twin::new(cfg).unwrap();
    arm_in_front_of_door(&mut twin);
    let k = twin.target_part();
    twin.set_part_opening(k, 0.2).unwrap();
    twin
}

#[test]
fn when_rays_are_cropped_to_the_object_or_split_over_threads_expect_the_same_cloud() {
    let mut full = SceneConfig::default();
    full.observation.crop_to_object = false;
    full.observation.raycast_threads = 1;
    let reference = posed_twin(&full).observe().unwrap();
    assert!(reference.points.len() > 1000);
    for (crop, threads) in [(true, 1), (false, 2), (true, 3)] {
        let mut cfg = full.clone();
        cfg.observation.crop_to_object = crop;
        cfg.observation.raycast_threads = threads;
        let obs = posed_twin(&cfg).observe().unwrap();
        assert_eq!(
            obs.candidates, reference.candidates,
            "crop {crop}, {threads} threads"
        );
        assert_eq!(
            obs.points, reference.points,
            "crop {crop}, {threads} threads"
        );
        assert_eq!(obs.mask, reference.mask);
        if !crop {
            assert_eq!(obs.depth.depth_m, reference.depth.depth_m);
            assert_eq!(obs.depth.segment, reference.depth.segment);
        }
    }
    // The crop really skips pixels: background rows read as empty.
    let mut cfg = full.clone();
    cfg.observation.crop_to_object = true;
    let twin = posed_twin(&cfg);
    let (u0, u1, v0, v1) = twin
        .object_pixel_bounds()
        .expect("object in front of the camera");
    let cropped = (u1 + 1 - u0) * (v1 + 1 - v0);
    let all = reference.depth.width * reference.depth.height;
    assert!(cropped < all, "crop {cropped} of {all} pixels");
}

#[test]
fn when_the_arm_occludes_the_object_expect_the_crop_to_keep_the_occlusion() {
    // Robot pixels inside the object's rectangle must still hide the object with the crop on.
    let mut full = SceneConfig::default();
    full.observation.crop_to_object = false;
    let reference = posed_twin(&full).observe().unwrap();
    let mut cfg = full.clone();
    cfg.observation.crop_to_object = true;
    let twin = posed_twin(&cfg);
    let (u0, u1, v0, v1) = twin.object_pixel_bounds().unwrap();
    let robot = Segment::Robot.id();
    let w = reference.depth.width;
    let inside_robot = (v0..=v1)
        .flat_map(|v| (u0..=u1).map(move |u| v * w + u))
        .filter(|&i| reference.depth.segment[i] == robot)
        .count();
    assert!(inside_robot > 0, "pose does not occlude the object");
    let cropped = posed_twin(&cfg).observe().unwrap();
    let still = (v0..=v1)
        .flat_map(|v| (u0..=u1).map(move |u| v * w + u))
        .filter(|&i| cropped.depth.segment[i] == robot)
        .count();
    assert_eq!(still, inside_robot);
}
