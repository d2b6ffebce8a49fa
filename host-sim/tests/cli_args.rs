//! The argument handling over random command lines drawn from every word
//! the parser knows, hostile values and the repository's files
//! ([`handctl_host_sim::cli::vocabulary`]): the parser never panics, every
//! refusal is a message that names the argument, and the subcommands cheap
//! enough to run (posture, circles, recognize, a plan's `--eval`) answer a
//! report or an error for whatever the parser let through.

use handctl_host_sim::cli::{self, vocabulary};
use proptest::prelude::*;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How the command lines ended, counted: (parsed, refused by the parser,
/// ran to a report, ran to an error).
static OUTCOMES: [AtomicUsize; 4] = [const { AtomicUsize::new(0) }; 4];

fn count(outcome: usize) {
    OUTCOMES[outcome].fetch_add(1, Ordering::Relaxed);
}

fn subcommands() -> &'static [vocabulary::Subcommand] {
    static SUBCOMMANDS: OnceLock<Vec<vocabulary::Subcommand>> = OnceLock::new();
    SUBCOMMANDS.get_or_init(vocabulary::subcommands)
}

/// Runs from the repository's root, where the input files' relative paths
/// (and the hands they name) resolve.
fn at_root() {
    static ONCE: OnceLock<()> = OnceLock::new();
    ONCE.get_or_init(|| {
        std::env::set_current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).unwrap();
    });
}

/// Flags that write files: left out of the command lines that are run.
const WRITES: [&str; 6] = ["--plot", "--log", "--csv", "--figures", "--out", "--rerun"];

#[test]
fn the_vocabulary_holds_every_subcommand_and_flag() {
    let flags_of = |name: &str| -> Vec<String> {
        subcommands()
            .iter()
            .find(|sub| sub.name == name)
            .map(|sub| sub.flags.iter().map(|f| f.name.clone()).collect())
            .unwrap_or_default()
    };
    assert_eq!(subcommands().len(), 14);
    assert!(flags_of("plan").contains(&"--eval".to_string()));
    assert!(flags_of("posture").contains(&"--r".to_string()));
    assert!(flags_of("sim").contains(&"--faults".to_string()));
    assert!(flags_of("serve").contains(&"--once".to_string()));
    assert!(flags_of("serve").contains(&"--socketcan".to_string()));
    assert!(flags_of("sim").contains(&"--rerun".to_string()));
    assert!(flags_of("monitor").contains(&"--rerun-connect".to_string()));
    assert!(flags_of("plan").contains(&"--rerun".to_string()));
    assert!(flags_of("circles").contains(&"--rerun-spawn".to_string()));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]

    #[test]
    fn any_command_line_is_parsed_or_refused_naming_the_argument(
        choices in prop::collection::vec(any::<u16>(), 0..10)
    ) {
        let line = vocabulary::command_line(subcommands(), &choices);
        let parsed = cli::parse(&line);
        count(usize::from(parsed.is_err()));
        if let Err(error) = parsed {
            let message = error.render().to_string();
            prop_assert!(!message.trim().is_empty(), "{line:?}: an empty message");
            if error.kind() == clap::error::ErrorKind::ValueValidation {
                prop_assert!(
                    message.contains("for '"),
                    "{line:?}: a refused value without its argument: {message}"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn the_cheap_subcommands_run_whatever_the_parser_accepts(
        (sub, base) in prop::sample::select(vec![
            ("posture", "hands/wrap/case-study.toml --finger index"),
            ("circles", "examples/circles/trio.toml"),
            ("recognize", "examples/grasps/example-1.toml"),
            ("plan", "plans/parallel.toml --eval"),
        ]),
        choices in prop::collection::vec(any::<u16>(), 0..4)
    ) {
        at_root();
        let cheap: Vec<_> = subcommands().iter().filter(|s| s.name == sub).cloned().collect();
        let mut line = vocabulary::command_line(&cheap, &[&[0], choices.as_slice()].concat());
        // The subcommand's file and required flags first, so that most
        // lines reach the code behind the parser; the random words follow
        // (a flag's value, another file, a repeated flag).
        for (at, word) in base.split(' ').enumerate() {
            line.insert(2 + at, word.to_string());
        }
        let writes = line.iter().any(|w| WRITES.iter().any(|flag| w.starts_with(flag)));
        if writes {
            return Ok(());
        }
        if let Ok(parsed) = cli::parse(&line) {
            let ran = cli::run(parsed.command);
            count(2 + usize::from(ran.is_err()));
            if let Err(error) = ran {
                prop_assert!(!format!("{error:#}").trim().is_empty(), "{line:?}: an empty error");
            }
        }
    }
}

/// Prints the counts of the two properties above (`--nocapture`), once
/// both have run: a property that parses nothing or runs nothing tests
/// nothing, so each outcome must have happened.
#[test]
fn zz_the_random_command_lines_reach_every_outcome() {
    any_command_line_is_parsed_or_refused_naming_the_argument();
    the_cheap_subcommands_run_whatever_the_parser_accepts();
    let [parsed, refused, reports, errors] = OUTCOMES.each_ref().map(|n| n.load(Ordering::Relaxed));
    println!(
        "command lines: {parsed} parsed, {refused} refused; run: {reports} reports, {errors} errors"
    );
    assert!(parsed > 0 && refused > 0 && reports > 0 && errors > 0);
}
