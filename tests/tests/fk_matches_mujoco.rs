//! The controller's kinematic chain (parsed from robots/sawyer/sawyer.xml) against MuJoCo's
//! compiled model of the same file, at 1,000 random configurations.

mod common;

use mujoco_rs::prelude::MjtObjBase;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn when_fk_is_compared_with_mujoco_site_and_body_poses_at_1000_configurations_expect_1e9_agreement()
{
    let mut twin = common::twin_with_part("door");
    let robot = twin.robot().clone();
    let site = robot.chain.tip_name().to_string();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let (mut worst_p, mut worst_r, mut worst_j) = (0.0f64, 0.0f64, 0.0f64);
    let site_id = twin
        .model()
        .name_to_id(MjtObjBase::mjOBJ_SITE, &site)
        .unwrap();
    let dofs: Vec<usize> = robot
        .chain
        .joint_names()
        .iter()
        .map(|n| twin.model().jnt_dofadr()[twin.joint_id(n).unwrap()] as usize)
        .collect();
    let bodies: Vec<usize> = robot
        .chain
        .links()
        .iter()
        .map(|l| {
            twin.model()
                .name_to_id(MjtObjBase::mjOBJ_BODY, &l.body)
                .unwrap_or_else(|| panic!("body {} not in the model", l.body))
        })
        .collect();
    let mut frames = Vec::new();
    let mut worst_body = 0.0f64;
    for _ in 0..1000 {
        let q: [f64; 7] = std::array::from_fn(|i| {
            rng.random_range(robot.limits.position_min_rad[i]..=robot.limits.position_max_rad[i])
        });
        twin.set_arm_qpos(&q).unwrap();
        let mj = twin.site_pose(&site).unwrap();
        let fk = robot.chain.forward(&q).unwrap();
        worst_p = worst_p.max((mj.translation.vector - fk.translation.vector).norm());
        worst_r = worst_r.max(mj.rotation.angle_to(&fk.rotation));
        robot.chain.body_frames_into(&q, &mut frames).unwrap();
        assert_eq!(frames.len(), bodies.len());
        for (f, &b) in frames.iter().zip(&bodies) {
            let p = twin.data().xpos()[b];
            let w = twin.data().xquat()[b];
            let mq = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                w[0], w[1], w[2], w[3],
            ));
            let dp = (nalgebra::Vector3::new(p[0], p[1], p[2]) - f.translation.vector).norm();
            worst_body = worst_body.max(dp).max(mq.angle_to(&f.rotation));
        }
        let jac = robot.chain.jacobian(&q).unwrap();
        let (jp, jr) = twin.data().jac_site(true, true, site_id);
        let nv = twin.model().ffi().nv as usize;
        for (c, &d) in dofs.iter().enumerate() {
            for r in 0..3 {
                worst_j = worst_j.max((jac[(r, c)] - jp[r * nv + d]).abs());
                worst_j = worst_j.max((jac[(r + 3, c)] - jr[r * nv + d]).abs());
            }
        }
    }
    assert!(worst_p < 1e-9, "worst position error {worst_p:e} m");
    assert!(worst_r < 1e-9, "worst rotation error {worst_r:e} rad");
    assert!(worst_j < 1e-9, "worst Jacobian entry error {worst_j:e}");
    assert!(
        worst_body < 1e-9,
        "worst body frame error {worst_body:e} (m or rad)"
    );
}
