//! `flowbot`: the command line of the FlowBot++ digital twin.

use std::path::PathBuf;

use std::process::ExitCode;

use anyhow::Result;
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};
use flowbot_tools::output::StdoutError;
use tracing_subscriber::EnvFilter;

mod commands;
mod training;

/// mimalloc: burn's CPU backend allocates a tensor for every operation of a training step, and
/// the perception a buffer per layer (`flowprojnet` README, "Speed and memory").
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// FlowBot++ digital twin and controller.
#[derive(Debug, Parser)]
#[command(name = "flowbot", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options shared by commands that build a scene.
#[derive(Debug, Clone, Args)]
pub struct SceneArgs {
    /// Scene configuration (TOML). Without it the embedded default scene is used; `flowbot
    /// config` prints it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Part to move (overrides task.part), e.g. "door" or "drawer".
    #[arg(long)]
    pub part: Option<String>,
    /// A benchmark instance as the object (`flowbot objects list`), e.g. microwave-0007; its
    /// target part becomes the task. Camera, physics and observation settings still come from
    /// --config.
    #[arg(long, value_name = "ID")]
    pub instance: Option<String>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Write the assembled scene MJCF for inspection (open it in MuJoCo's `simulate`).
    Scene(commands::scene::SceneCmd),
    /// Render one observation: depth PNGs, segmented PLY with flow and projection, JSON summary.
    Observe(commands::observe::ObserveCmd),
    /// Print the embedded default scene configuration as TOML.
    Config(commands::config::ConfigCmd),
    /// Run one closed-loop episode: trace CSV, per-replan estimates JSON, summary.
    Run(commands::run::RunCmd),
    /// Evaluate policies over parts and seeded scene variations (parallel, resumable).
    Eval(commands::eval::EvalCmd),
    /// Measure physics step, observation, label and control-tick times (prints figures).
    Bench(commands::bench::BenchCmd),
    /// The procedural 21-category object benchmark: list, show, manifest.
    Objects(commands::objects::ObjectsCmd),
    /// Generate the FlowProjNet training dataset from the benchmark (parallel, resumable).
    Dataset(commands::dataset::DatasetCmd),
    /// Train FlowProjNet on a dataset: checkpoints, resume, time budget, JSON record.
    Train(commands::train::TrainCmd),
    /// FlowProjNet accuracy per category on a dataset split (markdown table + JSON).
    Metrics(commands::metrics::MetricsCmd),
}

/// Exit status when the reader of standard output closed the pipe (128 + SIGPIPE, as the
/// shell's own tools): the command ends quietly.
const EXIT_BROKEN_PIPE: u8 = 141;

/// Let every subcommand (and theirs) take negative numbers as option values, so
/// `--latency-s -0.1` reaches the option's own check instead of reading as a flag.
fn allow_negative_numbers(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|a| {
        if a.get_action().takes_values() {
            a.allow_negative_numbers(true)
        } else {
            a
        }
    })
    .mut_subcommands(allow_negative_numbers)
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            EnvFilter::try_from_env("FLOWBOT_LOG").unwrap_or_else(|_| EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let matches = allow_negative_numbers(Cli::command()).get_matches();
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => e.exit(),
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e)
            if e.chain().any(|c| {
                c.downcast_ref::<StdoutError>()
                    .is_some_and(|s| s.is_broken_pipe())
            }) =>
        {
            ExitCode::from(EXIT_BROKEN_PIPE)
        }
        Err(e) => {
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "Error: {e:?}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Scene(c) => c.run(),
        Command::Observe(c) => c.run(),
        Command::Config(c) => c.run(),
        Command::Run(c) => c.run(),
        Command::Eval(c) => c.run(),
        Command::Bench(c) => c.run(),
        Command::Objects(c) => c.run(),
        Command::Dataset(c) => c.run(),
        Command::Train(c) => c.run(),
        Command::Metrics(c) => c.run(),
    }
}
