//! `floorplan_localizer params [--format text|markdown|yaml]`: every parameter of the node with
//! its type, default, range and doc line, from the parameter tree itself (the README's table
//! and `config/floorplan_localizer.yaml` are this output, checked by tests/config_files.rs).

use anyhow::Result;
use fpl_engine::params::{DEFAULT_NODE_NAME, ParamDescriptor, Params};
use fpl_node::parameters::is_live_param;

/// Arguments of `params`.
#[derive(Debug, clap::Args)]
pub struct ParamsArgs {
    /// `text` (one parameter per line), `markdown` (the README's table) or `yaml` (a params
    /// file with every default).
    #[arg(long, default_value = "text", value_parser = ["text", "markdown", "yaml"])]
    pub format: String,
}

/// The range of a descriptor as the listing shows it (`-` for non-numeric parameters).
fn range_text(d: &ParamDescriptor) -> String {
    d.range.map_or("-".to_string(), |r| r.to_string())
}

/// The README's parameter table.
pub fn markdown_table() -> String {
    let mut out = String::from(
        "| parameter | type | default | range | set at run time | what it does |\n|---|---|---|---|---|---|\n",
    );
    for d in Params::descriptors() {
        out.push_str(&format!(
            "| `{}` | {} | `{}` | {} | {} | {} |\n",
            d.name,
            d.type_name,
            d.default,
            range_text(&d),
            if is_live_param(&d.name) {
                "yes"
            } else {
                "no (restart)"
            },
            d.doc.replace('|', "\\|")
        ));
    }
    out
}

/// The listing in `format`.
fn listing(format: &str) -> String {
    match format {
        "markdown" => markdown_table(),
        "yaml" => Params::default().to_yaml(DEFAULT_NODE_NAME.trim_start_matches('/')),
        _ => Params::descriptors()
            .iter()
            .map(|d| {
                format!(
                    "{} ({}, default {}, range {}): {}\n",
                    d.name,
                    d.type_name,
                    d.default,
                    range_text(d),
                    d.doc
                )
            })
            .collect(),
    }
}

/// Runs the subcommand (a closed pipe, as with `| head`, ends it quietly).
pub fn run(args: &ParamsArgs) -> Result<()> {
    use std::io::Write;
    match std::io::stdout()
        .lock()
        .write_all(listing(&args.format).as_bytes())
    {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_numeric_parameter_has_a_range_in_the_table() {
        let table = markdown_table();
        for d in Params::descriptors() {
            let numeric = d.type_name.starts_with("double") || d.type_name.starts_with("integer");
            assert_eq!(numeric, d.range.is_some(), "{}: {}", d.name, d.type_name);
            assert!(table.contains(&format!("| `{}` |", d.name)), "{}", d.name);
        }
    }
}
