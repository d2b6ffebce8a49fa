//! Any bytes as a `handctl` command line: pairs of bytes pick the words
//! (the subcommand, its flags as the parser declares them, hostile and
//! plausible values, the repository's files: `cli::vocabulary`). The parser
//! answers a command or an error whose message is not empty; a refused
//! value names its argument; and a parsed `posture`, `circles` or
//! `recognize` that writes no file runs to a report or an error, never a
//! panic.
#![no_main]

use handctl_host_sim::cli::{self, vocabulary};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn subcommands() -> &'static [vocabulary::Subcommand] {
    static SUBCOMMANDS: OnceLock<Vec<vocabulary::Subcommand>> = OnceLock::new();
    SUBCOMMANDS.get_or_init(|| {
        // The input files are named from the repository's root.
        let _ = std::env::set_current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
        vocabulary::subcommands()
    })
}

const RUN: [&str; 3] = ["posture", "circles", "recognize"];
const WRITES: [&str; 6] = ["--plot", "--log", "--csv", "--figures", "--out", "--rerun"];

fuzz_target!(|data: &[u8]| {
    let choices: Vec<u16> = data
        .chunks(2)
        .map(|pair| u16::from_le_bytes([pair[0], pair.get(1).copied().unwrap_or(0)]))
        .take(16)
        .collect();
    let line = vocabulary::command_line(subcommands(), &choices);
    match cli::parse(&line) {
        Err(error) => {
            let message = error.render().to_string();
            assert!(!message.trim().is_empty(), "{line:?}");
            if error.kind() == clap::error::ErrorKind::ValueValidation {
                assert!(message.contains("for '"), "{line:?}: {message}");
            }
        }
        Ok(parsed) => {
            let runs = line.get(1).is_some_and(|sub| RUN.contains(&sub.as_str()))
                && !line
                    .iter()
                    .any(|w| WRITES.iter().any(|flag| w.starts_with(flag)));
            if runs {
                if let Err(error) = cli::run(parsed.command) {
                    assert!(!format!("{error:#}").trim().is_empty(), "{line:?}");
                }
            }
        }
    }
});
