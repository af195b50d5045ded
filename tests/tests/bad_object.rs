//! Bad scene objects (user MJCF and URDF files, cabinet parameters, benchmark placements) are
//! refused before any episode with an error that names the field, the file and the resolved
//! path; the project's own instances all pass the same checks.

mod common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use flowbot_objects::CabinetParams;
use flowbot_objects::benchmark::{Placement, ids, variant_ids};
use flowbot_objects::urdf::{MAX_LINKS, UrdfError, UrdfOptions, UrdfPart, parse_urdf};
use flowbot_twin::config::{
    BenchmarkObjectConfig, MjcfObjectConfig, MjcfPart, ObjectConfig, UrdfObjectConfig,
};
use flowbot_twin::variation::varied_scene;
use flowbot_twin::{SceneConfig, Twin, TwinError};

/// A box with a lid on a hinge, in front of the robot (the same as `bad_input.rs`'s). `POS` is
/// the box's position, `RANGE` the hinge's range, `EXTRA` more text inside `<mujoco>`.
const BOX: &str = r#"<mujoco><compiler angle="radian"/>EXTRA
  <worldbody><body name="box" pos="POS"><geom name="box/shell" type="box" size="0.2 0.2 0.2"/>
    <body name="box/lid" pos="0 0 0.21"><joint name="box/hinge" type="JTYPE" axis="0 1 0" range="RANGE"/>
      <geom name="box/lid_panel" type="box" size="0.2 0.2 0.01"/></body></body></worldbody></mujoco>"#;

fn box_xml(pos: &str, range: &str) -> String {
    BOX.replace("POS", pos)
        .replace("RANGE", range)
        .replace("JTYPE", "hinge")
        .replace("EXTRA", "")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    if let Some(d) = p.parent() {
        std::fs::create_dir_all(d).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn mjcf_cfg(path: PathBuf, root: &str, parts: &[(&str, &str, &str)]) -> SceneConfig {
    let mut cfg = SceneConfig::default();
    cfg.object = ObjectConfig::Mjcf(MjcfObjectConfig {
        path,
        root_body: root.into(),
        parts: parts
            .iter()
            .map(|(name, body, joint)| MjcfPart {
                name: (*name).into(),
                body: (*body).into(),
                joint: (*joint).into(),
            })
            .collect(),
    });
    cfg.task.part = parts.first().map(|p| p.0).unwrap_or("lid").into();
    cfg
}

fn lid_cfg(path: PathBuf) -> SceneConfig {
    mjcf_cfg(path, "box", &[("lid", "box/lid", "box/hinge")])
}

fn twin_err(cfg: &SceneConfig) -> String {
    match Twin::new(cfg) {
        Ok(_) => panic!("the scene must be refused"),
        Err(e) => e.to_string(),
    }
}

fn has_all(msg: &str, needles: &[&str]) {
    for n in needles {
        assert!(msg.contains(n), "{msg:?} does not mention {n:?}");
    }
}

/// A URDF chain of `n` links (`l0` … `l{n-1}`) joined by revolute joints, each link a small box.
fn urdf_chain(n: usize) -> String {
    let mut s = String::from("<robot name=\"chain\">\n");
    for i in 0..n {
        s += &format!(
            "<link name=\"l{i}\"><collision><geometry><box size=\"0.01 0.01 0.01\"/></geometry></collision></link>\n"
        );
    }
    for i in 1..n {
        s += &format!(
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.0005\"/><axis xyz=\"0 0 1\"/><limit lower=\"0\" upper=\"0.01\"/></joint>\n",
            i - 1
        );
    }
    s + "</robot>\n"
}

// ---- 7: parts are checked against the object -------------------------------------------------

#[test]
fn when_a_part_body_is_not_the_body_its_joint_moves_expect_error_naming_part_body_and_joint_body() {
    let dir = common::TempDir::new("bo-partbody");
    let p = write(&dir.0, "box.xml", &box_xml("0.9 0 0.3", "0 1.5"));
    let msg = twin_err(&mjcf_cfg(p, "box", &[("lid", "box", "box/hinge")]));
    has_all(
        &msg,
        &[
            "object.parts[0].body",
            "part 'lid'",
            "joint 'box/hinge' moves body 'box/lid', not 'box'",
        ],
    );
}

#[test]
fn when_a_part_names_the_robots_body_or_joint_expect_error_saying_it_is_the_robots() {
    let dir = common::TempDir::new("bo-robotpart");
    let p = write(&dir.0, "box.xml", &box_xml("0.9 0 0.3", "0 1.5"));
    let msg = twin_err(&mjcf_cfg(
        p.clone(),
        "box",
        &[("lid", "right_l0", "right_j0")],
    ));
    has_all(
        &msg,
        &[
            "object.parts[0].body",
            "right_l0",
            "not inside the object's root body 'box'",
            "robot's",
        ],
    );
    let msg = twin_err(&mjcf_cfg(
        p.clone(),
        "box",
        &[("lid", "box/lid", "right_j0")],
    ));
    has_all(
        &msg,
        &[
            "object.parts[0].joint",
            "moves body 'right_l0'",
            "robot's",
            "box/hinge",
        ],
    );
    // The robot as the object's root.
    let msg = twin_err(&mjcf_cfg(p, "base", &[("lid", "box/lid", "box/hinge")]));
    has_all(&msg, &["object.root_body", "= base", "part of the robot"]);
}

#[test]
fn when_the_root_body_is_world_expect_error_naming_object_root_body() {
    let dir = common::TempDir::new("bo-world");
    let p = write(&dir.0, "box.xml", &box_xml("0.9 0 0.3", "0 1.5"));
    let cfg = mjcf_cfg(p, "world", &[("lid", "box/lid", "box/hinge")]);
    let msg = cfg.validate().unwrap_err().to_string();
    has_all(&msg, &["object.root_body", "world body"]);
    assert!(Twin::new(&cfg).is_err());
}

// ---- 8: non-finite geometry ------------------------------------------------------------------

#[test]
fn when_mjcf_geometry_holds_nan_expect_error_naming_the_body_or_geom() {
    let dir = common::TempDir::new("bo-nan");
    let p = write(&dir.0, "box.xml", &box_xml("nan 0 0.3", "0 1.5"));
    let msg = twin_err(&lid_cfg(p));
    has_all(&msg, &["body 'box'", "non-finite position", "NaN"]);
    let text =
        box_xml("0.9 0 0.3", "0 1.5").replace("size=\"0.2 0.2 0.01\"", "size=\"0.2 inf 0.01\"");
    let p = write(&dir.0, "box2.xml", &text);
    let msg = twin_err(&lid_cfg(p));
    has_all(
        &msg,
        &[
            "geom 'box/lid_panel' of body 'box/lid'",
            "non-finite size",
            "inf",
        ],
    );
}

#[test]
fn when_a_placement_holds_nan_expect_error_naming_the_field() {
    let mut cfg = SceneConfig::for_instance("microwave-0000").unwrap();
    cfg.object = ObjectConfig::Benchmark(BenchmarkObjectConfig {
        id: "microwave-0000".into(),
        placement: Some(Placement {
            handle_m: [f64::NAN, -0.4, 1.0],
            yaw_rad: -0.6,
        }),
    });
    let msg = cfg.validate().unwrap_err().to_string();
    has_all(&msg, &["object.placement.handle_m[0]", "NaN", "finite"]);
    let mut cab = SceneConfig::default();
    if let ObjectConfig::Cabinet(c) = &mut cab.object {
        c.pose.position_m[1] = f64::NAN;
    }
    let msg = cab.validate().unwrap_err().to_string();
    has_all(&msg, &["object.pose.position_m[1]", "NaN"]);
    // The library refuses it too, naming the instance.
    let placed = flowbot_objects::benchmark::instance_placed(
        "microwave-0000",
        Some(Placement {
            handle_m: [0.8, -0.4, 1.0],
            yaw_rad: f64::NAN,
        }),
    );
    let Err(e) = placed else {
        panic!("a NaN yaw must be refused")
    };
    let e = e.to_string();
    has_all(&e, &["microwave-0000", "placement.yaw_rad"]);
}

// ---- 9: start-up interpenetration ------------------------------------------------------------

#[test]
fn when_the_object_overlaps_the_robot_expect_error_naming_both_geoms_and_the_depth() {
    let dir = common::TempDir::new("bo-overlap");
    // The box around the robot's pedestal.
    let p = write(&dir.0, "box.xml", &box_xml("0 0 0.3", "0 1.5"));
    let err = Twin::new(&lid_cfg(p)).err().expect("must fail");
    let msg = err.to_string();
    assert!(matches!(err, TwinError::StartOverlap(_)), "{msg}");
    has_all(
        &msg,
        &[
            "overlaps the robot",
            "box/",
            "robot geom",
            "mm",
            "at most 1 mm",
        ],
    );
}

#[test]
fn when_an_object_geom_sinks_into_the_floor_expect_error_naming_the_geom_and_the_depth() {
    let dir = common::TempDir::new("bo-floor");
    let p = write(&dir.0, "box.xml", &box_xml("0.9 0 0.1", "0 1.5"));
    let msg = twin_err(&lid_cfg(p));
    has_all(
        &msg,
        &[
            "overlaps the floor",
            "'box/shell'",
            "100.0 mm",
            "at most 1 mm",
        ],
    );
}

/// The check on every project instance: every benchmark instance, every training variant's
/// instances used for data, and seeded variations of the default scene build (no start overlap,
/// parts inside their objects, bounds met).
#[test]
fn when_every_project_instance_is_built_expect_none_refused() {
    let mut failures = Vec::new();
    let mut n = 0;
    let scenes = ids()
        .into_iter()
        .chain(variant_ids(
            flowbot_objects::benchmark::MAX_VARIANT_INSTANCES,
        ))
        .map(|id| (id.clone(), SceneConfig::for_instance(&id)))
        .chain((0..64).map(|seed| {
            (
                format!("default scene, seed {seed}"),
                Ok(varied_scene(&SceneConfig::default(), seed)),
            )
        }))
        .chain(["door", "drawer"].into_iter().map(|part| {
            let mut c = SceneConfig::default();
            c.task.part = part.into();
            c.task.initial_opening = 1.0;
            (format!("default scene, {part} open"), Ok(c))
        }));
    for (what, cfg) in scenes {
        n += 1;
        match cfg.and_then(|c| Twin::new(&c)) {
            Ok(_) => {}
            Err(e) => failures.push(format!("{what}: {e}")),
        }
    }
    assert!(n >= 552 + 64, "{n} scenes");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// ---- 11: <include> ---------------------------------------------------------------------------

#[test]
fn when_an_included_file_is_missing_expect_error_naming_the_include_and_the_resolved_path() {
    let dir = common::TempDir::new("bo-incmiss");
    let text = BOX
        .replace("POS", "0.9 0 0.3")
        .replace("RANGE", "0 1.5")
        .replace("JTYPE", "hinge")
        .replace("EXTRA", "\n  <include file=\"assets/handle.xml\"/>");
    let p = write(&dir.0, "box.xml", &text);
    let msg = twin_err(&lid_cfg(p.clone()));
    let resolved = dir.0.join("assets/handle.xml");
    has_all(
        &msg,
        &[
            &p.display().to_string(),
            "<include file=\"assets/handle.xml\">",
            &format!("cannot read {}", resolved.display()),
        ],
    );
}

#[test]
fn when_a_file_includes_others_expect_their_contents_merged_relative_to_the_including_file() {
    let dir = common::TempDir::new("bo-inc");
    // box.xml includes parts/lid.xml (a body inside the worldbody), which includes defaults.xml
    // from its own folder; a mesh asset comes from a top-level include.
    let main = r#"<mujoco><compiler angle="radian"/>
  <include file="parts/defaults.xml"/>
  <worldbody><body name="box" pos="0.9 0 0.3"><geom class="shell" type="box" size="0.2 0.2 0.2"/>
    <include file="parts/lid.xml"/>
  </body></worldbody></mujoco>"#;
    let lid = r#"<mujoco>
  <body name="box/lid" pos="0 0 0.21"><joint name="box/hinge" type="hinge" axis="0 1 0" range="0 1.5"/>
    <geom type="box" size="0.2 0.2 0.01"/><include file="knob.xml"/></body></mujoco>"#;
    let knob =
        r#"<mujoco><geom name="box/knob" type="sphere" size="0.02" pos="-0.15 0 0.02"/></mujoco>"#;
    let defaults = r#"<?xml version="1.0"?>
<mujoco><default><default class="shell"><geom rgba="0.2 0.5 0.8 1"/></default></default></mujoco>"#;
    let p = write(&dir.0, "box.xml", main);
    write(&dir.0, "parts/lid.xml", lid);
    write(&dir.0, "parts/knob.xml", knob);
    write(&dir.0, "parts/defaults.xml", defaults);
    let twin = Twin::new(&lid_cfg(p)).unwrap_or_else(|e| panic!("{e}"));
    let part = &twin.parts()[twin.target_part()];
    assert_eq!((part.closed, part.open), (0.0, 1.5));
    assert!(twin.scene_xml().contains("box/knob"));
    assert!(twin.scene_xml().contains("class=\"shell\""));
    // An include of itself is a cycle, named.
    let q = write(
        &dir.0,
        "loop.xml",
        &main.replace("parts/defaults.xml", "loop.xml"),
    );
    let msg = twin_err(&lid_cfg(q));
    has_all(&msg, &["loop.xml", "includes itself"]);
}

#[test]
fn when_includes_multiply_expect_a_size_refusal_not_an_exponential_blow_up() {
    let dir = common::TempDir::new("bo-incbomb");
    // Level k includes level k+1 sixteen times: 16^8 copies of the last level's text.
    for k in 0..8 {
        let inc = format!("<include file=\"l{}.xml\"/>", k + 1).repeat(16);
        write(
            &dir.0,
            &format!("l{k}.xml"),
            &format!("<mujoco>{inc}</mujoco>"),
        );
    }
    write(
        &dir.0,
        "l8.xml",
        &format!("<mujoco>{}</mujoco>", "<default/>".repeat(64)),
    );
    let text = BOX
        .replace("POS", "0.9 0 0.3")
        .replace("RANGE", "0 1.5")
        .replace("JTYPE", "hinge")
        .replace("EXTRA", "<include file=\"l0.xml\"/>");
    let p = write(&dir.0, "box.xml", &text);
    let t0 = Instant::now();
    let msg = twin_err(&lid_cfg(p));
    has_all(&msg, &["expand to more than 64 MiB"]);
    assert!(t0.elapsed().as_secs_f64() < 5.0, "{:?}", t0.elapsed());
}

// ---- 16: messages that say what is wrong -----------------------------------------------------

#[test]
fn when_the_yaw_is_nan_expect_a_message_about_finite_and_range_not_negative() {
    let mut cfg = SceneConfig::default();
    if let ObjectConfig::Cabinet(c) = &mut cfg.object {
        c.pose.yaw_rad = f64::NAN;
    }
    let msg = cfg.validate().unwrap_err().to_string();
    has_all(
        &msg,
        &["object.pose.yaw_rad", "NaN", "finite", "[-2π, 2π] rad"],
    );
    assert!(!msg.contains("not negative"), "{msg}");
}

#[test]
fn when_an_mjcf_range_is_reversed_expect_both_values_named() {
    let dir = common::TempDir::new("bo-range");
    let p = write(&dir.0, "box.xml", &box_xml("0.9 0 0.3", "1.5 0"));
    let msg = twin_err(&lid_cfg(p));
    has_all(
        &msg,
        &[
            "object.parts[0].joint",
            "box/hinge",
            "reversed",
            "lower 1.5 > upper 0",
        ],
    );
    assert!(!msg.contains("has no range"), "{msg}");
}

#[test]
fn when_the_urdf_scale_is_tiny_expect_object_scale_named_with_its_range() {
    let dir = common::TempDir::new("bo-scale");
    let p = write(&dir.0, "chain.urdf", &urdf_chain(3));
    let mut cfg = SceneConfig::default();
    cfg.object = ObjectConfig::Urdf(UrdfObjectConfig {
        path: p,
        joint: "j1".into(),
        part: "part".into(),
        name: "chain".into(),
        scale: 1e-9,
        pose: CabinetParams::default().pose,
    });
    cfg.task.part = "part".into();
    let msg = cfg.validate().unwrap_err().to_string();
    has_all(&msg, &["object.scale", "= 1e-9", "[0.05, 20]"]);
    assert!(!msg.contains("inertia"), "{msg}");
}

// ---- 17: plausibility bounds -----------------------------------------------------------------

#[test]
fn when_sizes_scales_angles_or_placements_are_implausible_expect_named_range_errors() {
    let urdf = "[object]\nkind = \"urdf\"\npath = \"x.urdf\"\njoint = \"j\"\n";
    let cases = [
        (
            "[object]\nkind = \"cabinet\"\nwidth_m = 1e6\n".to_string(),
            vec!["object.width_m", "= 1e6", "[0.01, 5] m"],
        ),
        (
            "[object]\nkind = \"cabinet\"\ndrawer_travel_m = 1e9\n".into(),
            vec!["object.drawer_travel_m", "[0.01, 5] m"],
        ),
        (
            "[object]\nkind = \"cabinet\"\n[object.pose]\nposition_m = [1.0, -0.6, 0.0]\nyaw_rad = 1e300\n"
                .into(),
            vec!["object.pose.yaw_rad", "= 1e300", "[-2π, 2π] rad"],
        ),
        (
            "[object]\nkind = \"cabinet\"\n[object.pose]\nposition_m = [1e6, -0.6, 0.0]\nyaw_rad = 0.0\n"
                .into(),
            vec!["object.pose.position_m[0]", "[-4, 4] m"],
        ),
        (format!("{urdf}scale = 1e6\n"), vec!["object.scale", "[0.05, 20]"]),
        (
            format!("{urdf}[object.pose]\nposition_m = [1.0, -0.6, -3.0]\nyaw_rad = 0.0\n"),
            vec!["object.pose.position_m[2]", "[0, 3] m", "floor"],
        ),
        (
            "[object]\nkind = \"benchmark\"\nid = \"microwave-0000\"\n[object.placement]\nhandle_m = [0.8, -0.4, -3.0]\nyaw_rad = 0.0\n"
                .into(),
            vec!["object.placement.handle_m[2]", "[0, 3] m"],
        ),
        (
            "[physics]\nsolver_iterations = 1000000\n".into(),
            vec!["physics.solver_iterations", "[1, 1000]"],
        ),
        (
            "[observation]\nnum_points = 1000000000\n".into(),
            vec!["observation.num_points", "16777216"],
        ),
        (
            "[camera]\nfx_px = 1e12\n".into(),
            vec!["camera.fx_px", "[1, 100000] px"],
        ),
        (
            "[camera]\nposition_m = [0.35, 0.65, 1e9]\n".into(),
            vec!["camera.position_m[2]", "[-10, 10] m"],
        ),
    ];
    for (toml, needles) in cases {
        let msg = SceneConfig::from_toml_str(&toml, "bounds.toml")
            .err()
            .unwrap_or_else(|| panic!("accepted: {toml}"))
            .to_string();
        has_all(&msg, &needles);
    }
    // Joint ranges: an MJCF slide of 10⁹ m, a URDF prismatic limit of 10⁹ m.
    let dir = common::TempDir::new("bo-bounds");
    let text = BOX
        .replace("POS", "0.9 0 0.3")
        .replace("RANGE", "0 1e9")
        .replace("JTYPE", "slide")
        .replace("EXTRA", "");
    let p = write(&dir.0, "box.xml", &text);
    let msg = twin_err(&lid_cfg(p));
    has_all(&msg, &["object.parts[0].joint", "box/hinge", "[-5, 5] m"]);
    let chain = urdf_chain(3).replacen("type=\"revolute\"", "type=\"prismatic\"", 1);
    let chain = chain.replacen("upper=\"0.01\"", "upper=\"1e9\"", 1);
    let u = parse_urdf(&chain, Path::new("/tmp/chain.urdf")).unwrap();
    let e = u
        .to_object(&UrdfOptions {
            parts: vec![UrdfPart {
                name: "p".into(),
                joint: "j1".into(),
            }],
            ..UrdfOptions::default()
        })
        .unwrap_err();
    assert!(matches!(e, UrdfError::ImplausibleRange { .. }), "{e}");
    has_all(
        &e.to_string(),
        &["/tmp/chain.urdf", "'j1'", "1000000000", "[-5, 5] m"],
    );
}

// ---- 20: object paths ------------------------------------------------------------------------

#[test]
fn when_a_scene_toml_names_a_relative_object_path_expect_it_resolved_against_the_toml_folder() {
    let dir = common::TempDir::new("bo-relpath");
    write(&dir.0, "objects/box.xml", &box_xml("0.9 0 0.3", "0 1.5"));
    let toml = "[object]\nkind = \"mjcf\"\npath = \"objects/box.xml\"\nroot_body = \"box\"\nparts = [{ name = \"lid\", body = \"box/lid\", joint = \"box/hinge\" }]\n[task]\npart = \"lid\"\n";
    let scene = write(&dir.0, "scenes/../scene.toml", toml);
    let cfg = SceneConfig::from_toml_file(&scene).unwrap();
    let ObjectConfig::Mjcf(m) = &cfg.object else {
        panic!("{:?}", cfg.object)
    };
    assert!(m.path.is_absolute(), "{}", m.path.display());
    assert_eq!(
        m.path.canonicalize().unwrap(),
        dir.0.join("objects/box.xml").canonicalize().unwrap()
    );
    // The working directory (the tests crate) holds no `objects/box.xml`: it loads from the
    // TOML's folder.
    assert!(!Path::new("objects/box.xml").exists());
    Twin::new(&cfg).unwrap_or_else(|e| panic!("{e}"));
    // Absolute paths are kept.
    let abs = dir.0.join("objects/box.xml");
    let toml_abs = toml.replace("objects/box.xml", &abs.display().to_string());
    let scene2 = write(&dir.0, "elsewhere/scene.toml", &toml_abs);
    let cfg2 = SceneConfig::from_toml_file(&scene2).unwrap();
    let ObjectConfig::Mjcf(m2) = &cfg2.object else {
        panic!()
    };
    assert_eq!(m2.path, abs);
}

#[test]
fn when_the_object_file_is_missing_expect_object_path_and_the_resolved_absolute_path() {
    let dir = common::TempDir::new("bo-missing");
    let toml = "[object]\nkind = \"mjcf\"\npath = \"nothere/box.xml\"\nroot_body = \"box\"\nparts = [{ name = \"lid\", body = \"box/lid\", joint = \"box/hinge\" }]\n[task]\npart = \"lid\"\n";
    let scene = write(&dir.0, "scene.toml", toml);
    let cfg = SceneConfig::from_toml_file(&scene).unwrap();
    let msg = twin_err(&cfg);
    let want = dir.0.join("nothere/box.xml");
    has_all(
        &msg,
        &["object.path", &want.display().to_string(), "cannot read"],
    );
    let toml = "[object]\nkind = \"urdf\"\npath = \"nothere/mobility.urdf\"\njoint = \"j\"\n[task]\npart = \"part\"\n";
    let scene = write(&dir.0, "urdf.toml", toml);
    let cfg = SceneConfig::from_toml_file(&scene).unwrap();
    let msg = twin_err(&cfg);
    let want = dir.0.join("nothere/mobility.urdf");
    has_all(
        &msg,
        &["object.path", &want.display().to_string(), "cannot read"],
    );
    // A missing scene file is named by its absolute path.
    let msg = SceneConfig::from_toml_file(Path::new("no_such_scene.toml"))
        .unwrap_err()
        .to_string();
    let cwd = std::env::current_dir().unwrap();
    has_all(
        &msg,
        &[&cwd.join("no_such_scene.toml").display().to_string()],
    );
}

// ---- 21: URDF size -----------------------------------------------------------------------------

#[test]
fn when_a_urdf_chain_has_5000_links_expect_a_quick_refusal_with_the_count() {
    let text = urdf_chain(5000);
    let t0 = Instant::now();
    let e = parse_urdf(&text, Path::new("/tmp/long.urdf")).unwrap_err();
    let dt = t0.elapsed().as_secs_f64();
    assert!(
        matches!(&e, UrdfError::TooLarge { count: 5000, max, .. } if *max == MAX_LINKS),
        "{e}"
    );
    has_all(
        &e.to_string(),
        &["/tmp/long.urdf", "5000 <link> elements", "at most 1000"],
    );
    assert!(dt < 2.0, "refusing took {dt:.2} s");
}

#[test]
fn when_a_urdf_chain_has_490_links_expect_it_to_load_in_linear_time() {
    let dir = common::TempDir::new("bo-chain");
    let t0 = Instant::now();
    let p = write(&dir.0, "chain.urdf", &urdf_chain(490));
    let u = flowbot_objects::urdf::load_urdf(&p).unwrap();
    assert_eq!(u.link_names().len(), 490);
    let mut cfg = SceneConfig::default();
    cfg.object = ObjectConfig::Urdf(UrdfObjectConfig {
        path: p,
        joint: "j489".into(),
        part: "tip".into(),
        name: "chain".into(),
        scale: 1.0,
        pose: flowbot_objects::Pose {
            position_m: [1.2, -0.8, 0.01],
            yaw_rad: 0.0,
        },
    });
    cfg.task.part = "tip".into();
    let twin = Twin::new(&cfg).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(twin.parts()[0].name, "tip");
    let dt = t0.elapsed().as_secs_f64();
    assert!(dt < 30.0, "loading took {dt:.2} s");
    // Parsing grows linearly: 4× the links (in a flat tree, no depth limit) takes well under
    // 16× the time.
    let flat = |n: usize| {
        let mut s = String::from("<robot name=\"flat\">\n<link name=\"root\"/>\n");
        for i in 0..n {
            s += &format!(
                "<link name=\"l{i}\"><collision><geometry><box size=\"0.01 0.01 0.01\"/></geometry></collision></link>\n<joint name=\"j{i}\" type=\"fixed\"><parent link=\"root\"/><child link=\"l{i}\"/></joint>\n"
            );
        }
        s + "</robot>\n"
    };
    let time = |n: usize| {
        let text = flat(n);
        let t = Instant::now();
        let u = parse_urdf(&text, Path::new("/tmp/flat.urdf")).unwrap();
        u.to_object(&UrdfOptions::default()).unwrap();
        t.elapsed().as_secs_f64()
    };
    let small = time(240).max(1e-4);
    let large = time(960);
    assert!(
        large < 10.0 * small + 0.05,
        "240 links: {small:.4} s, 960 links: {large:.4} s"
    );
}

#[test]
fn when_a_urdf_chain_is_deeper_than_mujoco_reads_expect_refusal_with_the_depth() {
    let e = parse_urdf(&urdf_chain(600), Path::new("/tmp/deep.urdf")).unwrap_err();
    assert!(matches!(&e, UrdfError::TooLarge { count: 600, .. }), "{e}");
    has_all(
        &e.to_string(),
        &[
            "/tmp/deep.urdf",
            "600 links on one path from the root link",
            "at most 490",
        ],
    );
}

#[test]
fn when_mjcf_bodies_nest_thousands_deep_expect_a_refusal_not_a_crash() {
    let dir = common::TempDir::new("bo-nest");
    let n = 20_000;
    let mut text = String::from("<mujoco><compiler angle=\"radian\"/><worldbody>");
    for i in 0..n {
        text += &format!("<body name=\"b{i}\">");
    }
    text += &"</body>".repeat(n);
    text += "</worldbody></mujoco>";
    let p = write(&dir.0, "deep.xml", &text);
    let msg = twin_err(&mjcf_cfg(p.clone(), "b0", &[("lid", "b1", "j1")]));
    has_all(
        &msg,
        &[
            &p.display().to_string(),
            "nest 20002 levels deep",
            "at most 495",
        ],
    );
}

// ---- 22: duplicate part names ----------------------------------------------------------------

#[test]
fn when_two_mjcf_parts_share_a_name_expect_error_naming_the_duplicate() {
    let dir = common::TempDir::new("bo-dup");
    let p = write(&dir.0, "box.xml", &box_xml("0.9 0 0.3", "0 1.5"));
    let cfg = mjcf_cfg(
        p.clone(),
        "box",
        &[("lid", "box/lid", "box/hinge"), ("lid", "box", "box/other")],
    );
    let msg = cfg.validate().unwrap_err().to_string();
    has_all(
        &msg,
        &["object.parts[1].name", "= lid", "object.parts[0]", "unique"],
    );
    assert!(Twin::new(&cfg).is_err());
    let cfg = mjcf_cfg(
        p,
        "box",
        &[
            ("lid", "box/lid", "box/hinge"),
            ("cover", "box/lid", "box/hinge"),
        ],
    );
    let msg = cfg.validate().unwrap_err().to_string();
    has_all(&msg, &["object.parts[1].joint", "box/hinge", "own joint"]);
}
