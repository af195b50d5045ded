//! Bad input gives a clear error that names what and where.

mod common;

use flowbot_controller::{JointCommand, Plant, PlantStatus};
use flowbot_twin::config::{MjcfObjectConfig, MjcfPart, ObjectConfig};
use flowbot_twin::{SceneConfig, Twin, TwinError};

fn mjcf_object(dir: &std::path::Path, body: &str) -> std::path::PathBuf {
    let p = dir.join("object.xml");
    std::fs::write(&p, body).unwrap();
    p
}

fn cfg_with_object(path: std::path::PathBuf, joint: &str) -> SceneConfig {
    let mut cfg = SceneConfig::default();
    cfg.object = ObjectConfig::Mjcf(MjcfObjectConfig {
        path,
        root_body: "box".into(),
        parts: vec![MjcfPart {
            name: "lid".into(),
            body: "box/lid".into(),
            joint: joint.into(),
        }],
    });
    cfg.task.part = "lid".into();
    cfg
}

const BOX: &str = r#"<mujoco><compiler angle="radian"/>
  <asset>MESH</asset>
  <worldbody><body name="box" pos="0.9 0 0.3"><geom type="box" size="0.2 0.2 0.2" GEOM/>
    <body name="box/lid" pos="0 0 0.21"><joint name="box/hinge" type="hinge" axis="0 1 0" range="0 1.5"/>
      <geom type="box" size="0.2 0.2 0.01"/></body></body></worldbody></mujoco>"#;

#[test]
fn when_object_mjcf_is_valid_expect_parts_read_from_the_compiled_model() {
    let dir = common::TempDir::new("ok");
    let p = mjcf_object(&dir.0, &BOX.replace("MESH", "").replace("GEOM", ""));
    let twin = Twin::new(&cfg_with_object(p, "box/hinge")).unwrap();
    let part = &twin.parts()[twin.target_part()];
    assert_eq!((part.closed, part.open), (0.0, 1.5));
    assert_eq!(part.joint_type, flowbot_objects::JointType::Revolute);
}

#[test]
fn when_a_mesh_file_is_missing_expect_compile_error_naming_the_file() {
    let dir = common::TempDir::new("mesh");
    let p = mjcf_object(
        &dir.0,
        &BOX.replace("MESH", r#"<mesh name="m" file="meshes/handle.obj"/>"#)
            .replace("GEOM", ""),
    );
    let err = Twin::new(&cfg_with_object(p, "box/hinge"))
        .err()
        .expect("must fail");
    let msg = err.to_string();
    assert!(matches!(err, TwinError::Compile { .. }), "{msg}");
    assert!(
        msg.contains("handle.obj"),
        "error does not name the mesh: {msg}"
    );
}

#[test]
fn when_a_part_joint_name_is_unknown_expect_error_listing_known_joints() {
    let dir = common::TempDir::new("joint");
    let p = mjcf_object(&dir.0, &BOX.replace("MESH", "").replace("GEOM", ""));
    let msg = Twin::new(&cfg_with_object(p, "box/hing"))
        .err()
        .expect("must fail")
        .to_string();
    assert!(
        msg.contains("unknown joint 'box/hing'") && msg.contains("box/hinge"),
        "{msg}"
    );
}

#[test]
fn when_object_file_uses_degrees_expect_error_naming_the_file() {
    let dir = common::TempDir::new("deg");
    let p = mjcf_object(
        &dir.0,
        &BOX.replace(r#"<compiler angle="radian"/>"#, "")
            .replace("MESH", "")
            .replace("GEOM", ""),
    );
    let msg = Twin::new(&cfg_with_object(p.clone(), "box/hinge"))
        .err()
        .expect("must fail")
        .to_string();
    assert!(
        msg.contains(&p.display().to_string()) && msg.contains("radian"),
        "{msg}"
    );
}

#[test]
fn when_object_xml_is_broken_expect_parse_error_naming_the_file() {
    let dir = common::TempDir::new("xml");
    let p = mjcf_object(&dir.0, "<mujoco><worldbody><body></mujoco>");
    let msg = Twin::new(&cfg_with_object(p.clone(), "box/hinge"))
        .err()
        .expect("must fail")
        .to_string();
    assert!(
        msg.contains("object.xml") && msg.contains("XML parse error"),
        "{msg}"
    );
}

#[test]
fn when_camera_joint_or_site_name_is_unknown_expect_error_naming_it_and_listing_known() {
    let mut twin = common::twin_with_part("door");
    let err = twin.use_camera("realsense").unwrap_err().to_string();
    assert!(
        err.contains("unknown camera 'realsense'") && err.contains("depth_cam"),
        "{err}"
    );
    twin.use_camera("depth_cam").unwrap();
    let err = twin.joint_id("no_such_joint").unwrap_err().to_string();
    assert!(
        err.contains("unknown joint 'no_such_joint'") && err.contains("right_j0"),
        "{err}"
    );
    let err = twin.site_pose("no_such_site").unwrap_err().to_string();
    assert!(
        err.contains("unknown site 'no_such_site'") && err.contains("grasp_site"),
        "{err}"
    );
    let mut cfg = SceneConfig::default();
    cfg.camera.name = String::new();
    let msg = Twin::new(&cfg).err().unwrap().to_string();
    assert!(msg.contains("camera.name"), "{msg}");
}

#[test]
fn when_task_part_is_unknown_expect_error_listing_parts() {
    let mut cfg = SceneConfig::default();
    cfg.task.part = "lid".into();
    let msg = Twin::new(&cfg).err().unwrap().to_string();
    assert!(
        msg.contains("unknown part 'lid'") && msg.contains("door") && msg.contains("drawer"),
        "{msg}"
    );
}

#[test]
fn when_a_command_contains_nan_expect_rejection_naming_the_field_and_state_kept() {
    let mut twin = common::twin_with_part("door");
    let q = twin.arm_qpos();
    let good = JointCommand::hold(q, 0.01);
    twin.set_command(&good).unwrap();
    let mut bad = good;
    bad.position_rad[3] = f64::NAN;
    let msg = twin.set_command(&bad).unwrap_err().to_string();
    assert!(
        msg.contains("position_rad[3]") && msg.contains("NaN"),
        "{msg}"
    );
    assert_eq!(
        twin.command(),
        &good,
        "the previous command must stay latched"
    );
    match Plant::write(&mut twin, &bad) {
        PlantStatus::CommandRejected { field, .. } => assert_eq!(field, "position_rad[3]"),
        s => panic!("expected rejection, got {s:?}"),
    }
    twin.step_n(10).unwrap();
}

#[test]
fn when_a_position_command_leaves_the_joint_range_expect_rejection_naming_the_joint() {
    let mut twin = common::twin_with_part("door");
    let mut q = twin.arm_qpos();
    q[1] = 3.0;
    let msg = twin
        .set_command(&JointCommand::hold(q, 0.0))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("right_j1") && msg.contains("outside the joint range"),
        "{msg}"
    );
}

#[test]
fn when_config_values_are_bad_expect_errors_naming_the_field() {
    let cases = [
        ("[physics]\ntimestep_s = -0.001\n", "physics.timestep_s"),
        ("[camera]\nwidth_px = 0\n", "camera.width_px"),
        ("[camera]\nmin_depth_m = 5.0\n", "camera.min_depth_m"),
        ("[observation]\nnum_points = 0\n", "observation.num_points"),
        (
            "[object]\nkind = \"cabinet\"\nhandle_radius_m = 0.03\n",
            "object.handle_radius_m",
        ),
        ("[physics]\nintegrator = \"verlet\"\n", "physics.integrator"),
        ("[physics]\ntimestep = 0.001\n", "unknown field `timestep`"),
    ];
    for (toml, needle) in cases {
        let msg = SceneConfig::from_toml_str(toml, "test.toml")
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains(needle),
            "config {toml:?}: error {msg:?} does not mention {needle}"
        );
    }
    let round = SceneConfig::from_toml_str(&SceneConfig::default().to_toml(), "default").unwrap();
    assert_eq!(round, SceneConfig::default());
}

#[test]
fn when_the_state_goes_nan_expect_a_simulation_error_not_a_silent_reset() {
    let mut twin = common::twin_with_part("door");
    twin.step_n(5).unwrap();
    let t = twin.time_s();
    twin.data_mut().qvel_mut()[0] = f64::NAN;
    let err = twin.step().unwrap_err();
    assert!(matches!(err, TwinError::Simulation { .. }), "{err}");
    assert!(err.to_string().contains("mjWARN_BADQVEL"), "{err}");
    assert!(
        twin.time_s() >= t,
        "time went backwards: the state was reset"
    );
    assert!(
        twin.data().qvel()[0].is_nan(),
        "MuJoCo reset the state instead of reporting it"
    );
    assert!(
        twin.step().is_err(),
        "a faulted twin must refuse to continue"
    );
    let mut s = Default::default();
    assert!(matches!(
        Plant::read(&mut twin, &mut s),
        PlantStatus::Fault { .. }
    ));
}
