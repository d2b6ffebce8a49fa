//! `handctl dbc --node N`: the DBC file of node N.

use crate::files::dbc;
use anyhow::{Context, Result};
use clap::Args;
use handctl_core::wire::NodeId;
use std::path::PathBuf;
use std::process::ExitCode;

/// Write the DBC file of one node.
#[derive(Args, Debug)]
pub struct DbcArgs {
    /// The node ID, 1 to 7 (`can/handctl.dbc` is node 1's).
    #[arg(long, value_parser = super::args::node_id, default_value = "1")]
    node: NodeId,
    /// Write it to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: DbcArgs) -> Result<ExitCode> {
    let text = dbc::for_node(dbc::NODE_1, args.node)?;
    match &args.out {
        Some(path) => {
            std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?
        }
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}
