//! `flowbot config`.

use anyhow::Result;
use clap::Args;
use flowbot_tools::out;
use flowbot_twin::SceneConfig;

/// Print the embedded default configuration.
#[derive(Debug, Args)]
pub struct ConfigCmd {}

impl ConfigCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        out!("{}", SceneConfig::default().to_toml())?;
        Ok(())
    }
}
