//! Shared helpers for the workspace integration tests.
#![allow(dead_code)]

use flowbot_twin::{SceneConfig, Twin};

/// The embedded default scene with the given target part.
pub fn twin_with_part(part: &str) -> Twin {
    let mut cfg = SceneConfig::default();
    cfg.task.part = part.to_string();
    Twin::new(&cfg).expect("default scene builds")
}

/// A temporary folder removed on drop.
pub struct TempDir(pub std::path::PathBuf);

impl TempDir {
    /// Create a fresh folder under the system temp dir.
    pub fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!(
            "flowbot-test-{tag}-{}-{:?}",
            std::process::id(),
            std::thread::current().id()
        ));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
