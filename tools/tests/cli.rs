//! The `flowbot` command line, run as a user would.

use std::path::PathBuf;
use std::process::Command;

fn flowbot() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flowbot"))
}

fn tmp(tag: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("flowbot-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

/// Fail with the command's stderr unless it exited successfully.
fn assert_ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The `summary.json` a command wrote into `dir`.
fn read_summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn when_help_is_asked_for_any_subcommand_expect_usage_text() {
    for sub in [
        &[][..],
        &["scene"],
        &["observe"],
        &["config"],
        &["bench"],
        &["run"],
        &["eval"],
    ] {
        let out = flowbot().args(sub).arg("--help").output().unwrap();
        assert!(out.status.success(), "{sub:?} --help failed");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("Usage:"), "{sub:?} --help: {text}");
    }
}

#[test]
fn when_observe_runs_on_the_default_scene_expect_png_ply_and_summary() {
    let dir = tmp("observe");
    let out = flowbot()
        .args(["observe", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_ok(&out);
    for f in [
        "depth.png",
        "depth_preview.png",
        "segmentation.png",
        "cloud.ply",
        "scene.xml",
        "summary.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let png = std::fs::read(dir.join("depth.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let summary: serde_json::Value = read_summary(&dir);
    assert_eq!(summary["points"], 2048);
    assert_eq!(summary["target"]["part"], "door");
    assert!(summary["target"]["masked_points"].as_u64().unwrap() > 100);
    let ply = std::fs::read_to_string(dir.join("cloud.ply")).unwrap();
    assert!(ply.starts_with("ply\nformat ascii 1.0"));
    assert!(
        ply.contains("element vertex 2048")
            && ply.contains("property double flow_x")
            && ply.contains("property double proj_z")
    );
    let rows = ply.split("end_header\n").nth(1).unwrap().lines().count();
    assert_eq!(rows, 2048);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn when_scene_is_written_expect_mjcf_that_names_robot_object_and_camera() {
    let dir = tmp("scene");
    let file = dir.join("scene.xml");
    let out = flowbot()
        .args(["scene", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert_ok(&out);
    let xml = std::fs::read_to_string(&file).unwrap();
    for needle in [
        "right_j6",
        "cabinet/door_hinge",
        "cabinet/drawer_slide",
        "depth_cam",
        "autoreset=\"disable\"",
    ] {
        assert!(xml.contains(needle), "scene lacks {needle}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn when_config_file_has_a_bad_value_expect_nonzero_exit_and_message_naming_the_field() {
    let dir = tmp("badcfg");
    let cfg = dir.join("bad.toml");
    let default = flowbot().arg("config").output().unwrap();
    let text = String::from_utf8(default.stdout)
        .unwrap()
        .replace("num_points = 2048", "num_points = 0");
    std::fs::write(&cfg, text).unwrap();
    let out = flowbot()
        .args(["observe", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("observation.num_points"), "{err}");
    assert!(!dir.join("o").exists(), "no outputs on a bad config");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn when_metrics_gets_an_opening_outside_zero_to_one_expect_an_error_naming_the_option() {
    let dir = tmp("metrics-fraction");
    let out = flowbot()
        .args(["metrics", "--data"])
        .arg(dir.join("no-data"))
        .args([
            "--weights",
            "controller/flowprojnet/weights/flowprojnet.safetensors",
            "--max-joint-fraction",
            "1.5",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--max-joint-fraction"), "{err}");
    assert!(err.contains("1.5"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn when_run_executes_one_episode_expect_trace_replans_and_summary() {
    let dir = tmp("run");
    // A fault.json of an earlier run does not stay beside this run's outputs.
    std::fs::write(dir.join("fault.json"), b"{\"stale\": true}").unwrap();
    let out = flowbot()
        .args(["run", "--part", "drawer", "--perception", "oracle", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_ok(&out);
    let summary: serde_json::Value = read_summary(&dir);
    assert_eq!(summary["metrics"]["success"], true, "{summary}");
    assert_eq!(summary["perception"], "oracle", "{summary}");
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    assert!(lines.next().unwrap().starts_with("time_s,phase,q0"));
    assert!(lines.count() > 5000, "trace too short");
    let replans: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("replans.json")).unwrap()).unwrap();
    assert!(replans.as_array().unwrap().len() >= 2);
    assert!(
        !dir.join("fault.json").exists(),
        "a stale fault.json stayed beside a run without a fault"
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.contains(".tmp-")),
        "temporary files left: {names:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn when_eval_is_interrupted_and_rerun_expect_it_resumes_without_repeating_episodes() {
    let dir = tmp("eval");
    let args = |seeds: &str| {
        let mut c = flowbot();
        c.args([
            "eval",
            "--parts",
            "drawer",
            "--policies",
            "flowbot_pp",
            "--perceptions",
            "oracle",
            "--seeds",
            seeds,
            "--out",
        ])
        .arg(&dir);
        c
    };
    let first = args("1").output().unwrap();
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let second = args("2").output().unwrap();
    assert!(
        second.status.success(),
        "{}",
        String::from_utf8_lossy(&second.stderr)
    );
    let text = String::from_utf8_lossy(&second.stdout);
    assert!(text.contains("1 episodes to run (1 already in"), "{text}");
    let lines = std::fs::read_to_string(dir.join("results.jsonl"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(lines, 2);
    let table = std::fs::read_to_string(dir.join("table.md")).unwrap();
    assert!(
        table.contains("| flowbot_pp (oracle) |") && table.contains("Success rate"),
        "{table}"
    );
    assert!(table.contains("2 episodes;"), "{table}");
    let jsonl = dir.join("results.jsonl");
    let before = std::fs::read(&jsonl).unwrap();

    // A part, a policy and a perception given twice run once and count once.
    let mut twice = args("2");
    twice.args(["--parts", "drawer,drawer", "--perceptions", "oracle,oracle"]);
    let out = twice.output().unwrap();
    assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("0 episodes to run (2 already in"), "{text}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--parts: 'drawer' given more than once"),
        "{err}"
    );
    let table = std::fs::read_to_string(dir.join("table.md")).unwrap();
    assert!(table.contains("2 episodes;"), "{table}");

    // Resuming with other settings is refused, naming what differs; nothing is changed.
    let mut other = args("2");
    other.args(["--horizon", "3"]);
    let out = other.output().unwrap();
    assert!(!out.status.success(), "resumed with another horizon");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("controller.horizon_steps") && err.contains("--fresh"),
        "{err}"
    );
    assert_eq!(std::fs::read(&jsonl).unwrap(), before);

    // A torn last line (a kill mid-write) is cut off on resume; the rows before it stay.
    let mut torn = before.clone();
    torn.extend_from_slice(b"{\"part\":\"drawer\",\"pol");
    std::fs::write(&jsonl, &torn).unwrap();
    let out = args("2").output().unwrap();
    assert_ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("removed a torn last line"), "{err}");
    assert_eq!(std::fs::read(&jsonl).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn when_run_uses_the_default_perception_expect_the_shipped_network_to_drive_the_episode() {
    let dir = tmp("run_learned");
    let out = flowbot()
        .args(["run", "--part", "drawer", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_ok(&out);
    let summary: serde_json::Value = read_summary(&dir);
    assert_eq!(summary["perception"], "learned", "{summary}");
    assert_eq!(summary["metrics"]["limit_violations"], 0, "{summary}");
    let replans: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("replans.json")).unwrap()).unwrap();
    assert!(
        !replans.as_array().unwrap().is_empty(),
        "the network's prediction led to a grasp plan: {replans}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn when_weights_are_corrupt_expect_an_error_naming_the_file() {
    let dir = tmp("bad_weights");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("broken.safetensors");
    std::fs::write(&bad, b"not a safetensors file").unwrap();
    let out = flowbot()
        .args(["run", "--part", "drawer", "--weights"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("broken.safetensors"), "{err}");
    assert!(
        !dir.join("o").exists(),
        "no outputs with unreadable weights"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
