//! Placeholder for the `fit_sim2` subcommand, filled in by the foundation work.

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct FitSim2Args {}

/// Runs the subcommand.
pub fn run(_args: &FitSim2Args) -> anyhow::Result<()> {
    anyhow::bail!("not implemented yet")
}
