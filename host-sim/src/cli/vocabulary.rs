//! The words a command line is made of, for testing the argument handling
//! the way a careless or hostile user meets it: every subcommand and flag
//! the parser knows (read from the parser itself, so a new flag is covered
//! the day it is added), the repository's input files, and values chosen to
//! break a parser (NaN, infinities, signs, huge and empty numbers, paths
//! that are not files) beside plausible ones.
//!
//! The `cli_args` fuzz target and the argument property tests
//! (`host-sim/tests/cli_args.rs`) draw their command lines from it.

use super::Cli;
use clap::CommandFactory;

/// Values that have broken, or could break, a value parser or the code
/// behind it, and plausible ones (so that some lines get past the parser
/// to the code behind it).
pub const VALUES: &[&str] = &[
    "60,5",
    "40",
    "1234",
    "0.01",
    "",
    " ",
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "infinity",
    "18446744073709551616",
    "-9223372036854775809",
    "4294967296",
    "1,2",
    "1,",
    ",",
    "nan,nan",
    "1e308,1e308",
    "inf,0",
    "0,0,0",
    "x",
    "--",
    "-",
    "=",
    "é",
    "\u{0}",
    "index",
    "thumb",
    "little",
    "inproc",
    "qemu",
    "virtual",
    "realtime",
    "target",
    "127.0.0.1:0",
    "256.0.0.1:1",
    "localhost:99999",
    "/",
    "/dev/null",
    "/dev/zero",
    "/nonexistent/file.toml",
];

/// The repository's input files, relative to its root: every kind the
/// subcommands take.
pub const INPUT_FILES: &[&str] = &[
    "scenarios/open-close.toml",
    "scenarios/dropout.toml",
    "scenarios/grasp/box-translation.toml",
    "faults/all.toml",
    "profiles/grasp.toml",
    "plans/parallel.toml",
    "plans/inclined.toml",
    "hands/wrap/case-study.toml",
    "hands/lms/average-adult.toml",
    "examples/circles/trio.toml",
    "examples/grasps/example-1.toml",
];

/// A subcommand as the parser declares it.
#[derive(Clone, Debug)]
pub struct Subcommand {
    /// Its name (`sim`).
    pub name: String,
    /// Its long flags (`--seed`), each with whether it takes a value and
    /// the values an enumerated one allows.
    pub flags: Vec<Flag>,
}

/// A long flag of a subcommand.
#[derive(Clone, Debug)]
pub struct Flag {
    /// `--name`.
    pub name: String,
    /// Whether a value follows it.
    pub takes_value: bool,
    /// The values of an enumerated flag (empty for any other).
    pub choices: Vec<String>,
}

/// Every subcommand with its flags, read from the parser.
pub fn subcommands() -> Vec<Subcommand> {
    Cli::command()
        .get_subcommands()
        .map(|sub| Subcommand {
            name: sub.get_name().to_string(),
            flags: sub
                .get_arguments()
                .filter_map(|arg| {
                    Some(Flag {
                        name: format!("--{}", arg.get_long()?),
                        takes_value: arg.get_action().takes_values(),
                        choices: arg
                            .get_possible_values()
                            .iter()
                            .map(|v| v.get_name().to_string())
                            .collect(),
                    })
                })
                .collect(),
        })
        .collect()
}

/// A command line from `choices`, one word (or a flag and its value) per
/// choice after the first, which picks the subcommand. For each later
/// choice the low two bits pick what comes: one of the subcommand's flags
/// (with a value when it takes one: an allowed choice, a value of
/// [`VALUES`] or a file), a flag joined to a value (`--flag=value`), a bare
/// value or an input file; the other bits pick which.
pub fn command_line(subcommands: &[Subcommand], choices: &[u16]) -> Vec<String> {
    let mut line = vec!["handctl".to_string()];
    let Some((&first, rest)) = choices.split_first() else {
        return line;
    };
    let Some(sub) = subcommands.get(usize::from(first) % subcommands.len().max(1)) else {
        return line;
    };
    line.push(sub.name.clone());
    for &choice in rest {
        let pick = usize::from(choice >> 2);
        let value = VALUES[pick % VALUES.len()];
        let file = INPUT_FILES[pick % INPUT_FILES.len()];
        let flag = sub.flags.get(pick % sub.flags.len().max(1));
        match (choice & 3, flag) {
            (0, Some(flag)) => {
                line.push(flag.name.clone());
                if flag.takes_value {
                    line.push(match (pick / 7 % 3, flag.choices.is_empty()) {
                        (0, false) => flag.choices[pick / 21 % flag.choices.len()].clone(),
                        (1, _) => file.to_string(),
                        _ => VALUES[pick / 21 % VALUES.len()].to_string(),
                    });
                }
            }
            (1, Some(flag)) => line.push(format!("{}={value}", flag.name)),
            (3, _) => line.push(file.to_string()),
            _ => line.push(value.to_string()),
        }
    }
    line
}
