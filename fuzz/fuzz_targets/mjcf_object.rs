//! A user MJCF object on arbitrary text: written to a file and built into a `Twin` (the default
//! scene with an MJCF object: root body `box`, one part `lid` = body `box/lid` moved by joint
//! `box/hinge`), which runs the project's checks and MuJoCo's compiler. Slow (a compile per
//! input): run it for minutes, not hours.

#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use flowbot_twin::config::{MjcfObjectConfig, MjcfPart, ObjectConfig};
use flowbot_twin::{SceneConfig, Twin};
use libfuzzer_sys::fuzz_target;

fn file() -> &'static PathBuf {
    static FILE: OnceLock<PathBuf> = OnceLock::new();
    FILE.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("flowbot-fuzz-mjcf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temporary folder");
        dir.join("object.xml")
    })
}

fuzz_target!(|data: &[u8]| {
    let path = file();
    if std::fs::write(path, data).is_err() {
        return;
    }
    let mut cfg = SceneConfig::default();
    cfg.object = ObjectConfig::Mjcf(MjcfObjectConfig {
        path: path.clone(),
        root_body: "box".into(),
        parts: vec![MjcfPart {
            name: "lid".into(),
            body: "box/lid".into(),
            joint: "box/hinge".into(),
        }],
    });
    cfg.task.part = "lid".into();
    let _ = Twin::new(&cfg);
});
