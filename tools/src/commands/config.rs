//! `flowbot config`.

use anyhow::Result;
use clap::Args;
use flowbot_twin::SceneConfig;

/// Print the embedded default configuration.
#[derive(Debug, Args)]
pub struct ConfigCmd {}

impl ConfigCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        print!("{}", SceneConfig::default().to_toml());
        Ok(())
    }
}
