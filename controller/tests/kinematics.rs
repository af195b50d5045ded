//! Kinematics built from the robot description: structure, Jacobian against finite differences,
//! and clear errors for descriptions the parser does not interpret.

use flowbot_controller::kinematics::KinematicsError;
use flowbot_controller::mjcf::{Mjcf, parse_document};
use flowbot_controller::{DescriptionError, KinematicChain, RobotDescription};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn sawyer() -> RobotDescription {
    RobotDescription::from_mjcf(flowbot_robots::sawyer::MJCF, "sawyer.xml", "sawyer")
        .expect("sawyer description")
}

#[test]
fn when_sawyer_description_is_read_expect_seven_joints_limits_and_poses() {
    let r = sawyer();
    assert_eq!(
        r.chain.joint_names(),
        flowbot_robots::sawyer::ARM_JOINTS
            .map(String::from)
            .as_slice()
    );
    assert_eq!(
        r.limits.velocity_rad_s,
        vec![1.74, 1.328, 1.957, 1.957, 3.485, 3.485, 4.545]
    );
    assert_eq!(
        r.limits.effort_nm,
        vec![80.0, 80.0, 40.0, 40.0, 9.0, 9.0, 9.0]
    );
    assert_eq!(r.limits.position_min_rad[1], -3.8095);
    assert_eq!(r.limits.position_max_rad[1], 2.2736);
    assert_eq!(
        r.pose("neutral").unwrap(),
        &[0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161]
    );
    assert!(r.pose("nope").is_err());
    assert_eq!(r.chain.tip_name(), "grasp_site");
}

#[test]
fn when_jacobian_is_compared_with_finite_differences_expect_agreement() {
    let r = sawyer();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..200 {
        let q: Vec<f64> = (0..7)
            .map(|i| rng.random_range(r.limits.position_min_rad[i]..r.limits.position_max_rad[i]))
            .collect();
        let j = r.chain.jacobian(&q).unwrap();
        let x0 = r.chain.forward(&q).unwrap();
        let h = 1e-7;
        for c in 0..7 {
            let mut qp = q.clone();
            qp[c] += h;
            let x1 = r.chain.forward(&qp).unwrap();
            let dp = (x1.translation.vector - x0.translation.vector) / h;
            let dr = (x1.rotation * x0.rotation.inverse()).scaled_axis() / h;
            for k in 0..3 {
                assert!(
                    (dp[k] - j[(k, c)]).abs() < 1e-5,
                    "linear column {c} row {k}: fd {} vs {}",
                    dp[k],
                    j[(k, c)]
                );
                assert!(
                    (dr[k] - j[(k + 3, c)]).abs() < 1e-5,
                    "angular column {c} row {k}: fd {} vs {}",
                    dr[k],
                    j[(k + 3, c)]
                );
            }
        }
    }
}

#[test]
fn when_joint_vector_is_wrong_or_nan_expect_typed_error() {
    let r = sawyer();
    assert_eq!(
        r.chain.forward(&[0.0; 6]).unwrap_err(),
        KinematicsError::WrongLength {
            expected: 7,
            got: 6
        }
    );
    let mut q = [0.0; 7];
    q[3] = f64::NAN;
    match r.chain.forward(&q).unwrap_err() {
        KinematicsError::NotFinite { index, name, .. } => {
            assert_eq!(index, 3);
            assert_eq!(name, "right_j3");
        }
        e => panic!("unexpected {e:?}"),
    }
}

fn chain_of(xml: &str, site: &str) -> Result<KinematicChain, DescriptionError> {
    let doc = parse_document(xml, "test.xml")?;
    let m = Mjcf::new(&doc, "test.xml")?;
    KinematicChain::from_mjcf(&m, site)
}

#[test]
fn when_description_uses_euler_expect_unsupported_error_naming_body() {
    let xml = r#"<mujoco><worldbody><body name="b" euler="0 0 1"><joint name="j" range="-1 1"/><site name="s"/></body></worldbody></mujoco>"#;
    let e = chain_of(xml, "s").unwrap_err().to_string();
    assert!(e.contains("euler") && e.contains("'b'"), "{e}");
}

#[test]
fn when_site_is_unknown_expect_error_naming_it() {
    let xml = r#"<mujoco><worldbody><body name="b"><joint name="j" range="-1 1"/><site name="s"/></body></worldbody></mujoco>"#;
    let e = chain_of(xml, "tool").unwrap_err().to_string();
    assert!(e.contains("no site named 'tool'"), "{e}");
}

#[test]
fn when_xml_is_broken_expect_parse_error_with_position() {
    let e = chain_of("<mujoco><worldbody><body></worldbody></mujoco>", "s")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("test.xml") && e.contains("XML parse error"),
        "{e}"
    );
}

#[test]
fn when_joint_type_comes_from_default_class_expect_it_is_used() {
    let xml = r#"<mujoco><default><default class="slider"><joint type="slide" axis="1 0 0"/></default></default>
      <worldbody><body name="b" childclass="slider"><joint name="j" range="0 1"/><site name="s" pos="0 0 1"/></body></worldbody></mujoco>"#;
    let c = chain_of(xml, "s").unwrap();
    let x = c.forward(&[0.5]).unwrap();
    assert!((x.translation.vector - nalgebra::Vector3::new(0.5, 0.0, 1.0)).norm() < 1e-15);
}

#[test]
fn when_limit_list_has_wrong_length_expect_error_naming_entry() {
    let bad = flowbot_robots::sawyer::MJCF.replace(
        "data=\"1.74 1.328 1.957 1.957 3.485 3.485 4.545\"",
        "data=\"1.74 1.328\"",
    );
    let e = RobotDescription::from_mjcf(&bad, "bad.xml", "sawyer")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("sawyer/velocity_limit_rad_s") && e.contains("expected 7"),
        "{e}"
    );
}
