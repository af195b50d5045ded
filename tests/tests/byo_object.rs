//! "Bring your own object": articulated objects from a user's URDF (PartNet-Mobility layout) or
//! MJCF file load into the twin, move through their range, are seen by the camera, and bad input
//! gives errors that name what and where.

mod common;

use std::path::{Path, PathBuf};

use flowbot_objects::JointType;
use flowbot_objects::partnet_fixture::{
    FIXTURE_DOOR_JOINT, FIXTURE_DOOR_LINK, FIXTURE_DOOR_RANGE_RAD, FIXTURE_DRAWER_JOINT,
    FIXTURE_DRAWER_TRAVEL_M, FIXTURE_FIXED_JOINT, FIXTURE_SIZE_M, fixture_pose,
    write_partnet_fixture,
};
use flowbot_objects::urdf::{
    UrdfError, UrdfJointType, UrdfOptions, UrdfPart, list_movable_joints, parse_urdf, urdf_object,
};
use flowbot_twin::config::{MjcfObjectConfig, MjcfPart, ObjectConfig, UrdfObjectConfig};
use flowbot_twin::{SceneConfig, Segment, Twin, TwinError};

/// The PartNet-style fixture in a fresh folder; returns the folder guard and `mobility.urdf`.
fn fixture(tag: &str) -> (common::TempDir, PathBuf) {
    let dir = common::TempDir::new(tag);
    write_partnet_fixture(&dir.0).unwrap();
    let urdf = dir.0.join("mobility.urdf");
    (dir, urdf)
}

/// The default scene with a URDF object moving `joint` as part `part`.
fn urdf_scene(path: &Path, joint: &str, part: &str, scale: f64) -> SceneConfig {
    let mut pose = fixture_pose();
    pose.position_m[2] *= scale;
    let mut cfg = SceneConfig::default();
    cfg.object = ObjectConfig::Urdf(UrdfObjectConfig {
        path: path.to_path_buf(),
        joint: joint.into(),
        part: part.into(),
        name: "fixture".into(),
        scale,
        pose,
    });
    cfg.task.part = part.into();
    cfg
}

fn options(joint: &str) -> UrdfOptions {
    UrdfOptions {
        name: "fixture".into(),
        pose: fixture_pose(),
        parts: vec![UrdfPart {
            name: "part".into(),
            joint: joint.into(),
        }],
        ..UrdfOptions::default()
    }
}

/// Rewrite the fixture's URDF text.
fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "fixture has no {from:?}");
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

/// Push the target part with a constant generalised force for up to `seconds`; returns the
/// largest and the final joint value.
fn push(twin: &mut Twin, effort: f64, seconds: f64) -> (f64, f64) {
    let k = twin.target_part();
    let joint = twin.parts()[k].joint_id;
    let dof = twin.model().jnt_dofadr()[joint] as usize;
    twin.data_mut().qfrc_applied_mut()[dof] = effort;
    let steps = (seconds / twin.timestep_s()).round() as usize;
    let mut extreme = twin.part_qpos(k);
    for _ in 0..steps {
        twin.step().unwrap();
        let q = twin.part_qpos(k);
        extreme = if effort > 0.0 {
            extreme.max(q)
        } else {
            extreme.min(q)
        };
    }
    twin.data_mut().qfrc_applied_mut()[dof] = 0.0;
    (extreme, twin.part_qpos(k))
}

/// World-frame extent (max − min per axis) of the target part's geoms [m].
fn part_extent(twin: &Twin) -> [f64; 3] {
    let k = twin.target_part();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (g, seg) in twin.geom_segments().iter().enumerate() {
        if *seg != Segment::Part(k) {
            continue;
        }
        let b = twin.model().geom_aabb()[g];
        let p = twin.data().geom_xpos()[g];
        let m = twin.data().geom_xmat()[g];
        for c in 0..8 {
            let s = |bit: usize| if c & bit != 0 { 1.0 } else { -1.0 };
            let l = [b[0] + s(1) * b[3], b[1] + s(2) * b[4], b[2] + s(4) * b[5]];
            for i in 0..3 {
                let w = p[i] + m[3 * i] * l[0] + m[3 * i + 1] * l[1] + m[3 * i + 2] * l[2];
                lo[i] = lo[i].min(w);
                hi[i] = hi[i].max(w);
            }
        }
    }
    std::array::from_fn(|i| hi[i] - lo[i])
}

#[test]
fn when_the_partnet_fixture_is_loaded_expect_its_door_in_front_of_the_robot() {
    let (_dir, urdf) = fixture("byo-load");
    let twin = Twin::new(&urdf_scene(&urdf, FIXTURE_DOOR_JOINT, "door", 1.0)).unwrap();
    let part = &twin.parts()[twin.target_part()];
    assert_eq!(part.joint_type, JointType::Revolute);
    assert_eq!((part.closed, part.open), (0.0, FIXTURE_DOOR_RANGE_RAD));
    let spec = twin.object().part("door").unwrap();
    assert_eq!(spec.body, format!("fixture/{FIXTURE_DOOR_LINK}"));
    assert_eq!(spec.joint, format!("fixture/{FIXTURE_DOOR_JOINT}"));
    // The root body stands where the built-in cabinet stands, on the floor.
    let root = twin.data().xpos()[twin.object_root_body()];
    let cab = flowbot_objects::CabinetParams::default().pose.position_m;
    assert!((root[0] - cab[0]).abs() < 1e-9 && (root[1] - cab[1]).abs() < 1e-9);
    assert!((root[2] - (FIXTURE_SIZE_M[1] / 2.0 + 0.001)).abs() < 1e-9);
    // One part (the door: panel, bar, two posts); the rest (carcass and drawer) is the base.
    let count = |seg: Segment| twin.geom_segments().iter().filter(|s| **s == seg).count();
    assert_eq!(count(Segment::Part(0)), 4, "door geoms");
    assert_eq!(
        count(Segment::ObjectBase),
        6 + 8,
        "carcass and drawer geoms"
    );
    // The door front faces the robot: its panel's centre is nearer the origin than the carcass'.
    let door_body = part.body_id;
    let d = twin.data().xipos()[door_body];
    assert!(
        d[0].hypot(d[1]) < root[0].hypot(root[1]),
        "door {d:?} root {root:?}"
    );
}

#[test]
fn when_the_door_is_pushed_expect_its_hinge_to_travel_its_range_and_back() {
    let (_dir, urdf) = fixture("byo-door");
    let mut twin = Twin::new(&urdf_scene(&urdf, FIXTURE_DOOR_JOINT, "door", 1.0)).unwrap();
    let (max, end) = push(&mut twin, 3.0, 1.5);
    let hi = FIXTURE_DOOR_RANGE_RAD;
    assert!(max < hi + 0.03, "the door passed its limit: {max} > {hi}");
    assert!(
        (end - hi).abs() < 0.03,
        "the door stopped at {end}, not {hi}"
    );
    let (min, end) = push(&mut twin, -3.0, 1.5);
    assert!(min > -0.03, "the door passed its closed limit: {min}");
    assert!(end.abs() < 0.03, "the door closed to {end}, not 0");
}

#[test]
fn when_the_drawer_is_pulled_expect_its_slide_to_travel_its_range_and_back() {
    let (_dir, urdf) = fixture("byo-drawer");
    let mut twin = Twin::new(&urdf_scene(&urdf, FIXTURE_DRAWER_JOINT, "drawer", 1.0)).unwrap();
    let part = &twin.parts()[twin.target_part()];
    assert_eq!(part.joint_type, JointType::Prismatic);
    assert_eq!((part.closed, part.open), (0.0, FIXTURE_DRAWER_TRAVEL_M));
    let mass = twin.model().body_mass()[part.body_id];
    assert!((1.0..10.0).contains(&mass), "drawer mass {mass} kg");
    let (max, end) = push(&mut twin, 8.0, 1.0);
    let hi = FIXTURE_DRAWER_TRAVEL_M;
    // MuJoCo's limits are soft: the drawer hits its stop at about 0.8 m/s and rebounds.
    assert!(max < hi + 0.01, "the drawer passed its limit: {max} > {hi}");
    assert!((end - hi).abs() < 0.002, "the drawer stopped at {end}");
    let (min, end) = push(&mut twin, -8.0, 1.0);
    assert!(
        min > -0.01 && end.abs() < 0.002,
        "closed to {end} (min {min})"
    );
}

#[test]
fn when_the_fixture_is_left_alone_expect_its_parts_to_stay_put() {
    let (_dir, urdf) = fixture("byo-still");
    let mut cfg = urdf_scene(&urdf, FIXTURE_DRAWER_JOINT, "drawer", 1.0);
    cfg.task.initial_opening = 0.5;
    let mut twin = Twin::new(&cfg).unwrap();
    let k = twin.target_part();
    let q0 = twin.part_qpos(k);
    twin.step_n(500).unwrap();
    let door = twin
        .joint_qpos(&format!("fixture/{FIXTURE_DOOR_JOINT}"))
        .unwrap();
    assert!((twin.part_qpos(k) - q0).abs() < 1e-4, "the drawer drifted");
    assert!(door.abs() < 1e-4, "the door drifted to {door}");
}

#[test]
fn when_the_fixture_is_observed_expect_points_on_the_door() {
    let (_dir, urdf) = fixture("byo-observe");
    let mut cfg = urdf_scene(&urdf, FIXTURE_DOOR_JOINT, "door", 1.0);
    cfg.observation.num_points = 512;
    let mut twin = Twin::new(&cfg).unwrap();
    let obs = twin.observe().unwrap();
    let on_part = obs.mask.iter().filter(|m| **m).count();
    assert!(
        on_part > 50,
        "{on_part} of {} points on the door",
        obs.points.len()
    );
    assert!(
        obs.segments.contains(&Segment::ObjectBase),
        "no carcass points"
    );
    assert_eq!(obs.target_part, "door");
}

#[test]
fn when_the_scale_is_2_expect_the_part_extent_doubles() {
    let (_dir, urdf) = fixture("byo-scale");
    let one =
        part_extent(&Twin::new(&urdf_scene(&urdf, FIXTURE_DRAWER_JOINT, "drawer", 1.0)).unwrap());
    let twin2 = Twin::new(&urdf_scene(&urdf, FIXTURE_DRAWER_JOINT, "drawer", 2.0)).unwrap();
    let two = part_extent(&twin2);
    for i in 0..3 {
        assert!(
            (two[i] / one[i] - 2.0).abs() < 1e-6,
            "axis {i}: {} vs {}",
            two[i],
            one[i]
        );
    }
    // The drawer front is 0.183 m high (the URDF's mesh y becomes the world's z).
    assert!((one[2] - 0.183).abs() < 1e-6, "drawer height {}", one[2]);
    let part = &twin2.parts()[twin2.target_part()];
    assert_eq!(part.open, 2.0 * FIXTURE_DRAWER_TRAVEL_M, "travel scales");
}

#[test]
fn when_the_movable_joints_are_listed_expect_names_types_and_ranges() {
    let (_dir, urdf) = fixture("byo-list");
    let joints = list_movable_joints(&urdf).unwrap();
    let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, [FIXTURE_DOOR_JOINT, FIXTURE_DRAWER_JOINT]);
    assert_eq!(joints[0].joint_type, UrdfJointType::Revolute);
    assert_eq!(joints[0].range, Some((0.0, FIXTURE_DOOR_RANGE_RAD)));
    assert_eq!(joints[1].joint_type, UrdfJointType::Prismatic);
    assert_eq!(joints[1].range, Some((0.0, FIXTURE_DRAWER_TRAVEL_M)));
    assert_eq!(
        (joints[0].parent.as_str(), joints[0].child.as_str()),
        ("link_2", "link_0")
    );
    let line = joints[1].to_string();
    assert!(
        line.contains("joint_1 (prismatic, range [0, 0.25])"),
        "{line}"
    );
    for f in ["meta.json", "semantics.txt", "textured_objs/original-1.obj"] {
        assert!(
            urdf.parent().unwrap().join(f).is_file(),
            "fixture lacks {f}"
        );
    }
}

#[test]
fn when_a_mesh_file_is_missing_expect_an_error_naming_the_file_and_the_link() {
    let (dir, urdf) = fixture("byo-mesh");
    let mesh = dir.0.join("textured_objs/original-1.obj");
    std::fs::remove_file(&mesh).unwrap();
    match urdf_object(&urdf, &options(FIXTURE_DOOR_JOINT)).unwrap_err() {
        UrdfError::MissingMesh {
            link,
            filename,
            resolved,
            line,
            ..
        } => {
            assert_eq!(link, FIXTURE_DOOR_LINK);
            assert_eq!(filename, "textured_objs/original-1.obj");
            assert!(resolved.ends_with("textured_objs/original-1.obj"));
            assert!(line > 1);
        }
        e => panic!("expected MissingMesh, got {e}"),
    }
    let msg = Twin::new(&urdf_scene(&urdf, FIXTURE_DOOR_JOINT, "door", 1.0))
        .err()
        .expect("must fail")
        .to_string();
    assert!(
        msg.contains("object.path")
            && msg.contains("link 'link_0'")
            && msg.contains(&mesh.display().to_string()),
        "{msg}"
    );
}

#[test]
fn when_the_joint_name_is_unknown_expect_an_error_listing_the_movable_joints() {
    let (_dir, urdf) = fixture("byo-unknown");
    match urdf_object(&urdf, &options("joint_9")).unwrap_err() {
        UrdfError::UnknownJoint { name, known, .. } => {
            assert_eq!(name, "joint_9");
            assert_eq!(known, [FIXTURE_DOOR_JOINT, FIXTURE_DRAWER_JOINT]);
        }
        e => panic!("expected UnknownJoint, got {e}"),
    }
    let err = Twin::new(&urdf_scene(&urdf, "joint_9", "door", 1.0))
        .err()
        .expect("must fail");
    let msg = err.to_string();
    assert!(matches!(err, TwinError::UnknownName { .. }), "{msg}");
    assert!(
        msg.contains("unknown joint 'joint_9'")
            && msg.contains("object.joint")
            && msg.contains("joint_0, joint_1"),
        "{msg}"
    );
}

#[test]
fn when_the_named_joint_is_fixed_expect_an_error_saying_so() {
    let (_dir, urdf) = fixture("byo-fixed");
    let e = urdf_object(&urdf, &options(FIXTURE_FIXED_JOINT)).unwrap_err();
    assert!(
        matches!(&e, UrdfError::FixedJoint { name, known, .. } if name == FIXTURE_FIXED_JOINT && known.len() == 2),
        "{e}"
    );
    let msg = Twin::new(&urdf_scene(&urdf, FIXTURE_FIXED_JOINT, "door", 1.0))
        .err()
        .expect("must fail")
        .to_string();
    assert!(
        msg.contains("object.joint") && msg.contains("'joint_2' is fixed"),
        "{msg}"
    );
}

#[test]
fn when_the_named_joint_is_continuous_expect_a_no_range_error() {
    let (_dir, urdf) = fixture("byo-continuous");
    edit(
        &urdf,
        "name=\"joint_0\" type=\"revolute\"",
        "name=\"joint_0\" type=\"continuous\"",
    );
    let e = urdf_object(&urdf, &options(FIXTURE_DOOR_JOINT)).unwrap_err();
    assert!(
        matches!(&e, UrdfError::NoRange { name, kind: UrdfJointType::Continuous, .. } if name == FIXTURE_DOOR_JOINT),
        "{e}"
    );
    let msg = Twin::new(&urdf_scene(&urdf, FIXTURE_DOOR_JOINT, "door", 1.0))
        .err()
        .expect("must fail")
        .to_string();
    assert!(
        msg.contains("object.joint") && msg.contains("continuous without a range"),
        "{msg}"
    );
    // The other joints still load: a continuous joint is only refused as the part to move.
    let drawer = urdf_object(&urdf, &options(FIXTURE_DRAWER_JOINT)).unwrap();
    assert!(
        drawer
            .worldbody_xml
            .contains("name=\"fixture/joint_0\" type=\"hinge\"")
    );
}

#[test]
fn when_the_urdf_is_malformed_expect_an_error_with_line_and_column() {
    let (_dir, urdf) = fixture("byo-xml");
    edit(&urdf, "<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 1 0\">");
    let text = std::fs::read_to_string(&urdf).unwrap();
    let close_line = text.lines().position(|l| l.contains("</joint>")).unwrap() as u32 + 1;
    match urdf_object(&urdf, &options(FIXTURE_DOOR_JOINT)).unwrap_err() {
        e @ UrdfError::Xml { .. } => {
            let UrdfError::Xml { line, column, .. } = &e else {
                unreachable!()
            };
            assert_eq!(*line, close_line, "{e}");
            assert!(*column > 1, "{e}");
            assert!(
                e.to_string()
                    .contains(&format!("mobility.urdf:{line}:{column}")),
                "{e}"
            );
        }
        e => panic!("expected Xml, got {e}"),
    }
}

#[test]
fn when_a_geometry_is_unsupported_expect_an_error_naming_the_link_and_the_kind() {
    let text = r#"<robot name="r">
  <link name="base"><visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual></link>
  <link name="knob">
    <collision><geometry><capsule radius="0.01" length="0.1"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="knob"/><limit lower="0" upper="1"/></joint>
</robot>"#;
    let path = Path::new("/tmp/knob.urdf");
    match parse_urdf(text, path).unwrap_err() {
        UrdfError::UnsupportedGeometry {
            link, kind, line, ..
        } => {
            assert_eq!((link.as_str(), kind.as_str(), line), ("knob", "capsule", 4));
        }
        e => panic!("expected UnsupportedGeometry, got {e}"),
    }
    let dae = text.replace(
        r#"<capsule radius="0.01" length="0.1"/>"#,
        r#"<mesh filename="meshes/knob.dae"/>"#,
    );
    let e = parse_urdf(&dae, path).unwrap_err();
    assert!(
        matches!(&e, UrdfError::UnsupportedGeometry { link, kind, .. } if link == "knob" && kind == "mesh .dae"),
        "{e}"
    );
    assert!(e.to_string().contains("knob.dae"), "{e}");
}

#[test]
fn when_a_number_is_not_finite_expect_an_error_naming_the_attribute_and_the_joint() {
    let (_dir, urdf) = fixture("byo-nan");
    edit(&urdf, "upper=\"0.25\"", "upper=\"inf\"");
    match urdf_object(&urdf, &options(FIXTURE_DRAWER_JOINT)).unwrap_err() {
        UrdfError::NotFinite {
            element,
            attribute,
            context,
            value,
            ..
        } => {
            assert_eq!((element.as_str(), attribute.as_str()), ("limit", "upper"));
            assert_eq!(context, "joint 'joint_1'");
            assert_eq!(value, "inf");
        }
        e => panic!("expected NotFinite, got {e}"),
    }
    let (_dir2, urdf2) = fixture("byo-nan2");
    edit(
        &urdf2,
        "<origin xyz=\"0 0 0\"/>",
        "<origin xyz=\"0 NaN 0\"/>",
    );
    let e = urdf_object(&urdf2, &options(FIXTURE_DRAWER_JOINT)).unwrap_err();
    assert!(
        matches!(&e, UrdfError::NotFinite { element, attribute, .. } if element == "origin" && attribute == "xyz"),
        "{e}"
    );
}

#[test]
fn when_primitives_and_inertials_are_given_expect_them_compiled_and_scaled() {
    let dir = common::TempDir::new("byo-prim");
    let urdf = dir.0.join("chest.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="chest">
  <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 0.2"/><geometry><box size="0.4 0.5 0.4"/></geometry><material name="red"/></visual>
    <collision><origin xyz="0 0 0.2"/><geometry><box size="0.4 0.5 0.4"/></geometry></collision>
  </link>
  <link name="lid">
    <inertial><origin xyz="-0.2 0 0.01"/><mass value="1.5"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.05"/></inertial>
    <collision><origin xyz="-0.2 0 0.01" rpy="0 0 0"/><geometry><box size="0.4 0.5 0.02"/></geometry></collision>
    <collision><origin xyz="-0.35 0 0.05" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.01" length="0.12"/></geometry></collision>
    <visual><origin xyz="-0.35 0.1 0.05"/><geometry><sphere radius="0.015"/></geometry></visual>
  </link>
  <joint name="lid_hinge" type="revolute">
    <origin xyz="0.2 0 0.41" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <parent link="base"/><child link="lid"/><limit lower="0" upper="1.2" effort="10" velocity="1"/>
    <dynamics damping="0.3" friction="0.1"/>
  </joint>
</robot>"#,
    )
    .unwrap();
    for scale in [1.0, 2.0] {
        let mut cfg = urdf_scene(&urdf, "lid_hinge", "lid", scale);
        if let ObjectConfig::Urdf(u) = &mut cfg.object {
            u.pose.position_m[2] = 0.0;
        }
        let twin = Twin::new(&cfg).unwrap();
        let part = &twin.parts()[twin.target_part()];
        assert_eq!((part.closed, part.open), (0.0, 1.2));
        let mass = twin.model().body_mass()[part.body_id];
        let want = 1.5 * scale.powi(3);
        assert!((mass - want).abs() < 1e-9, "lid mass {mass}, want {want}");
        // Body ids follow the XML: the root link's body is the first child of the root body.
        let base = twin.model().body_mass()[twin.object_root_body() + 1];
        let want = 600.0 * 0.4 * 0.5 * 0.4 * scale.powi(3);
        assert!(
            (base - want).abs() < 1e-6 * want,
            "base mass {base}, want {want}"
        );
        assert!(twin.scene_xml().contains("rgba=\"0.8 0.1 0.1 1\""));
        assert!(
            twin.scene_xml()
                .contains("damping=\"0.3\" frictionloss=\"0.1\"")
        );
    }
}

const MJCF_CHEST: &str = r#"<mujoco><compiler angle="radian"/>
  <worldbody><body name="chest" pos="1.0 -0.6 0.2"><geom type="box" size="0.2 0.3 0.2"/>
    <body name="chest/lid" pos="0.2 0 0.21">
      <joint name="chest/lid_hinge" type="hinge" axis="0 -1 0" range="0 1.4"/>
      <geom type="box" size="0.2 0.3 0.01" pos="-0.2 0 0"/></body>
    <body name="chest/latch" pos="-0.21 0 0.1"><geom type="box" size="0.01 0.02 0.02"/></body>
    <body name="chest/knob" pos="-0.22 0.1 0.1"><joint name="chest/knob_spin" type="hinge" axis="1 0 0"/>
      <geom type="cylinder" size="0.02 0.01" euler="0 1.5707963 0"/></body>
  </body></worldbody></mujoco>"#;

fn mjcf_scene(path: PathBuf, body: &str, joint: &str) -> SceneConfig {
    let mut cfg = SceneConfig::default();
    cfg.object = ObjectConfig::Mjcf(MjcfObjectConfig {
        path,
        root_body: "chest".into(),
        parts: vec![MjcfPart {
            name: "lid".into(),
            body: body.into(),
            joint: joint.into(),
        }],
    });
    cfg.task.part = "lid".into();
    cfg
}

#[test]
fn when_an_mjcf_object_names_a_joint_expect_it_to_load_and_bad_joints_to_be_named() {
    let dir = common::TempDir::new("byo-mjcf");
    let path = dir.0.join("chest.xml");
    std::fs::write(&path, MJCF_CHEST).unwrap();
    let mut twin = Twin::new(&mjcf_scene(path.clone(), "chest/lid", "chest/lid_hinge")).unwrap();
    let part = &twin.parts()[twin.target_part()];
    assert_eq!(part.joint_type, JointType::Revolute);
    assert_eq!((part.closed, part.open), (0.0, 1.4));
    twin.set_part_opening(twin.target_part(), 1.0).unwrap();
    assert_eq!(twin.joint_qpos("chest/lid_hinge").unwrap(), 1.4);

    // A body without a joint (fixed): the error lists the object's movable joints only.
    let msg = Twin::new(&mjcf_scene(path.clone(), "chest/latch", "chest/latch"))
        .err()
        .expect("must fail")
        .to_string();
    assert!(
        msg.contains("unknown joint 'chest/latch'")
            && msg.contains("is fixed")
            && msg.contains("chest/lid_hinge, chest/knob_spin")
            && !msg.contains("right_j0"),
        "{msg}"
    );
    // A joint without a range has no closed and open state.
    let msg = Twin::new(&mjcf_scene(path, "chest/knob", "chest/knob_spin"))
        .err()
        .expect("must fail")
        .to_string();
    assert!(
        msg.contains("chest/knob_spin") && msg.contains("has no range"),
        "{msg}"
    );
}

#[test]
fn when_a_urdf_object_is_read_from_toml_expect_defaults_and_named_field_errors() {
    let toml = r#"
[object]
kind = "urdf"
path = "objects/7310/mobility.urdf"
joint = "joint_0"
part = "door"

[task]
part = "door"
"#;
    let cfg = SceneConfig::from_toml_str(toml, "byo.toml").unwrap();
    let ObjectConfig::Urdf(u) = &cfg.object else {
        panic!("not a URDF object: {:?}", cfg.object)
    };
    assert_eq!(u.path, PathBuf::from("objects/7310/mobility.urdf"));
    assert_eq!(
        (u.joint.as_str(), u.part.as_str(), u.name.as_str()),
        ("joint_0", "door", "object")
    );
    assert_eq!(u.scale, 1.0);
    assert_eq!(u.pose, flowbot_objects::CabinetParams::default().pose);
    let round = SceneConfig::from_toml_str(&cfg.to_toml(), "round trip").unwrap();
    assert_eq!(round, cfg);
    let cases = [
        (
            toml.replace("part = \"door\"\n\n", "part = \"door\"\nscale = 0.0\n\n"),
            "object.scale",
        ),
        (
            toml.replace("joint = \"joint_0\"", "joint = \"\""),
            "object.joint",
        ),
        (
            toml.replace("part = \"door\"\n\n", "part = \"door\"\nsize = 2\n\n"),
            "unknown field `size`",
        ),
        (
            toml.replace("joint = \"joint_0\"\n", ""),
            "missing field `joint`",
        ),
    ];
    for (text, needle) in cases {
        let msg = SceneConfig::from_toml_str(&text, "byo.toml")
            .unwrap_err()
            .to_string();
        assert!(msg.contains(needle), "{msg:?} does not mention {needle}");
    }
    let mut bad = urdf_scene(Path::new("x.urdf"), "joint_0", "door", 1.0);
    if let ObjectConfig::Urdf(u) = &mut bad.object {
        u.pose.yaw_rad = f64::NAN;
    }
    let msg = bad.validate().unwrap_err().to_string();
    assert!(msg.contains("object.pose.yaw_rad"), "{msg}");
}

#[test]
fn when_the_urdf_file_does_not_exist_expect_an_error_naming_it() {
    let dir = common::TempDir::new("byo-nofile");
    let path = dir.0.join("missing/mobility.urdf");
    let e = urdf_object(&path, &options("joint_0")).unwrap_err();
    assert!(
        matches!(&e, UrdfError::Read { path: p, .. } if p.ends_with("missing/mobility.urdf")),
        "{e}"
    );
}
