//! Placeholder for the `metrics` subcommand, filled in by the foundation work.

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct MetricsArgs {}

/// Runs the subcommand.
pub fn run(_args: &MetricsArgs) -> anyhow::Result<()> {
    anyhow::bail!("not implemented yet")
}
