//! Placeholder for the `density` subcommand, filled in by the foundation work.

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct DensityArgs {}

/// Runs the subcommand.
pub fn run(_args: &DensityArgs) -> anyhow::Result<()> {
    anyhow::bail!("not implemented yet")
}
