//! dm_control compatibility of the generated objects: each object's standalone MJCF
//! (`ObjectModel::to_mjcf`) is written to a temp folder and `tests/python/test_dm_control.py` runs
//! over it in the project venv (`tools/setup.sh` installs dm-control and pytest there). The Python
//! side checks that `dm_control.mjcf` parses each file, attaches it to an arena with a floor,
//! compiles and steps it with a finite state, and finds the object's joints under the attachment's
//! namespace.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use flowbot_objects::ObjectModel;

/// THE LIST OF MODELS UNDER TEST: the one place to extend. Each entry is (file stem, model): the
/// default cabinet and every benchmark instance (`flowbot_objects::benchmark::manifest()`).
fn models_under_test() -> Vec<(String, ObjectModel)> {
    let mut out = vec![(
        "cabinet_default".to_string(),
        flowbot_objects::CabinetParams::default()
            .build()
            .expect("default cabinet builds"),
    )];
    out.extend(flowbot_objects::benchmark::manifest().into_iter().map(|e| {
        match flowbot_objects::benchmark::build(&e.id) {
            Ok(model) => (e.id, model),
            Err(err) => panic!("benchmark instance {} does not build: {err}", e.id),
        }
    }));
    out
}

/// The workspace root (this crate lives in `tests/`).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .expect("workspace root exists")
}

/// A file stem safe for any file system and readable as a pytest case id.
fn file_stem(id: &str) -> String {
    id.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[test]
fn when_generated_objects_are_loaded_by_dm_control_expect_they_parse_attach_and_simulate() {
    let root = workspace_root();
    let python = root.join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run `bash tools/setup.sh` from the workspace root first \
         (it installs mujoco, dm-control and pytest into .venv)",
        python.display()
    );

    let dir = common::TempDir::new("dm-control");
    let models = models_under_test();
    assert!(!models.is_empty(), "no models under test");
    let mut written = Vec::new();
    for (id, model) in &models {
        let path = dir.0.join(format!("{}.xml", file_stem(id)));
        assert!(!path.exists(), "two models share the file name {path:?}");
        std::fs::write(&path, model.to_mjcf()).expect("write MJCF");
        written.push(path);
    }

    let out = Command::new(&python)
        .current_dir(&root)
        .args([
            "-m",
            "pytest",
            "-q",
            "--tb=line",
            "-p",
            "no:cacheprovider",
            "tests/python/test_dm_control.py",
        ])
        .env("FLOWBOT_MJCF_DIR", &dir.0)
        .env("MUJOCO_GL", "disable")
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .expect("run the venv's python");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let hint = if stderr.contains("No module named") || stdout.contains("No module named") {
        "\nhint: the venv lacks pytest or dm_control: run `bash tools/setup.sh`"
    } else {
        ""
    };
    assert!(
        out.status.success(),
        "pytest over {} model(s) failed ({}){hint}\n--- stdout ---\n{stdout}\n--- stderr ---\n{stderr}",
        written.len(),
        out.status
    );
    // Every written file was a test case that passed (pytest -q closes with "N passed").
    let expected = format!("{} passed", written.len() + 1);
    assert!(
        stdout.contains(&expected),
        "expected '{expected}' (one case per file plus the folder check)\n{stdout}"
    );
    println!("{stdout}");
}
