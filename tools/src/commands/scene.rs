//! `flowbot scene`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use flowbot_tools::outln;
use flowbot_tools::output::write_atomic;
use flowbot_twin::Twin;

use crate::SceneArgs;

/// Assemble the scene, check that MuJoCo compiles it, and write the MJCF.
#[derive(Debug, Args)]
pub struct SceneCmd {
    #[command(flatten)]
    scene: SceneArgs,
    /// Output MJCF file.
    #[arg(long, short, default_value = "out/scene.xml")]
    out: PathBuf,
}

impl SceneCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        let cfg = super::load_config(&self.scene)?;
        let twin = Twin::new(&cfg)?;
        if let Some(dir) = self.out.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        write_atomic(&self.out, twin.scene_xml().as_bytes())?;
        let m = twin.model().ffi();
        outln!(
            "wrote {} ({} bodies, {} joints, {} geoms, {} actuators; timestep {} s)",
            self.out.display(),
            m.nbody,
            m.njnt,
            m.ngeom,
            m.nu,
            twin.timestep_s()
        )?;
        for p in twin.parts() {
            outln!(
                "  part {:<8} joint {:<24} {:?} closed {:.4} open {:.4}",
                p.name,
                twin.model()
                    .id_to_name(mujoco_rs::prelude::MjtObjBase::mjOBJ_JOINT, p.joint_id)
                    .unwrap_or("?"),
                p.joint_type,
                p.closed,
                p.open
            )?;
        }
        Ok(())
    }
}
