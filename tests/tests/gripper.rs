//! The parallel-jaw gripper holds a handle bar and a panel edge against gravity.

mod common;

use flowbot_controller::JointCommand;
use flowbot_twin::config::{MjcfObjectConfig, MjcfPart, ObjectConfig};
use flowbot_twin::{SceneConfig, Twin};

/// A 2 kg probe on a vertical slide, centred between the pads of the gripper at the neutral pose.
fn probe_scene(dir: &std::path::Path, geom: &str, start_opening_m: f64) -> Twin {
    // The neutral pose (jaws along world y), not the default start pose turned away from the
    // camera.
    let mut cfg0 = SceneConfig::default();
    cfg0.robot.initial_pose = "neutral".into();
    let site = Twin::new(&cfg0)
        .unwrap()
        .site_pose("grasp_site")
        .unwrap()
        .translation
        .vector;
    let xml = format!(
        r#"<mujoco><compiler angle="radian"/><worldbody>
  <body name="probe" pos="{} {} {}">
    <body name="probe/bar"><joint name="probe/slide" type="slide" axis="0 0 1" range="-0.2 0.2"/>
      <geom {geom} mass="2.0" contype="1" conaffinity="3" friction="0.8 0.005 0.0001"/></body>
  </body></worldbody></mujoco>"#,
        site.x, site.y, site.z
    );
    let path = dir.join("probe.xml");
    std::fs::write(&path, xml).unwrap();
    let mut cfg = cfg0.clone();
    cfg.object = ObjectConfig::Mjcf(MjcfObjectConfig {
        path,
        root_body: "probe".into(),
        parts: vec![MjcfPart {
            name: "bar".into(),
            body: "probe/bar".into(),
            joint: "probe/slide".into(),
        }],
    });
    cfg.task.part = "bar".into();
    cfg.task.initial_opening = 0.5; // slide at 0
    cfg.robot.initial_gripper_opening_m = start_opening_m;
    Twin::new(&cfg).unwrap()
}

fn hold(twin: &mut Twin, opening_m: f64) -> (f64, f64) {
    let q = twin.arm_qpos();
    twin.set_command(&JointCommand::hold(q, opening_m)).unwrap();
    twin.step_n(200).unwrap();
    let settled = twin.joint_qpos("probe/slide").unwrap();
    twin.step_n(1000).unwrap();
    let end = twin.joint_qpos("probe/slide").unwrap();
    (settled, end)
}

#[test]
fn when_the_gripper_closes_on_a_handle_bar_expect_it_holds_2_kg_against_gravity() {
    let dir = common::TempDir::new("bar");
    // Horizontal bar, 22 mm diameter, across the jaw direction (world y at the neutral pose).
    let mut twin = probe_scene(
        &dir.0,
        r#"type="capsule" fromto="0 -0.06 0 0 0.06 0" size="0.011""#,
        0.011,
    );
    let (settled, end) = hold(&mut twin, 0.0);
    assert!(
        settled.abs() < 0.005,
        "bar slipped {settled} m while closing"
    );
    assert!(
        (end - settled).abs() < 0.001,
        "bar slipped {} m in 1 s while held",
        end - settled
    );
}

#[test]
fn when_the_gripper_pinches_a_panel_edge_expect_it_holds_2_kg_against_gravity() {
    let dir = common::TempDir::new("panel");
    // An 18 mm panel whose faces are normal to the jaw direction (world x at the neutral pose).
    let mut twin = probe_scene(&dir.0, r#"type="box" size="0.009 0.08 0.04""#, 0.009);
    let (settled, end) = hold(&mut twin, 0.0);
    assert!(
        settled.abs() < 0.005,
        "panel slipped {settled} m while closing"
    );
    assert!(
        (end - settled).abs() < 0.001,
        "panel slipped {} m in 1 s while held",
        end - settled
    );
}

#[test]
fn when_the_gripper_stays_open_expect_the_bar_falls() {
    let dir = common::TempDir::new("open");
    let mut twin = probe_scene(
        &dir.0,
        r#"type="capsule" fromto="0 -0.06 0 0 0.06 0" size="0.011""#,
        0.02,
    );
    let (_, end) = hold(&mut twin, 0.020833);
    assert!(
        end < -0.1,
        "an open gripper held the bar (slide at {end} m)"
    );
}
