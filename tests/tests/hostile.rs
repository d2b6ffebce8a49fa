//! Every shipped input file, mutated one place at a time the ways a careless
//! or hostile user would: each float as NaN or an infinity, each key
//! misspelt, each value of the wrong type, each integer out of its range,
//! each line deleted, the file cut short at each line. Each loader answers
//! every one, never with a panic: a refusal naming the file (and, where the
//! class says so, the key of the line), or, for a deletion, a cut or an
//! integer inside its type, the file's value with its default. The counts
//! of each class are printed (`--nocapture`) and docs/reliability.md
//! tabulates them.

use handctl_host_sim::files::circles::CircleProblem;
use handctl_host_sim::files::faults::FaultPlan;
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::files::lms_hand::LmsHandFile;
use handctl_host_sim::files::plan::PlanFile;
use handctl_host_sim::files::profile::ProfileScenario;
use handctl_host_sim::files::scenario::Scenario;
use handctl_host_sim::files::wrap_hand::WrapHand;
use handctl_tests::toml_files;
use std::path::{Path, PathBuf};

type Loader = fn(&Path) -> Option<String>;

fn error<T, E: std::fmt::Display>(result: Result<T, E>) -> Option<String> {
    result.err().map(|e| e.to_string())
}

/// The byte ranges of the float literals (a digit, a point, digits) of
/// `text`, outside comments and strings.
fn floats(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        let bytes = code.as_bytes();
        let mut i = 0;
        let mut in_string = false;
        while i < bytes.len() {
            let c = bytes[i];
            if c == b'"' {
                in_string = !in_string;
            }
            let starts = !in_string
                && (c.is_ascii_digit()
                    || (c == b'-' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)))
                && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'));
            if starts {
                let mut j = i + 1;
                while j < bytes.len()
                    && (bytes[j].is_ascii_alphanumeric()
                        || bytes[j] == b'.'
                        || bytes[j] == b'-'
                        || bytes[j] == b'_')
                {
                    j += 1;
                }
                if code[i..j].contains('.') && code[i..j].parse::<f64>().is_ok() {
                    out.push((offset + i, offset + j));
                }
                i = j;
                continue;
            }
            i += 1;
        }
        offset += line.len();
    }
    out
}

/// The key of the line holding byte `at` (`key = ...`), if it has one.
fn key_of(text: &str, at: usize) -> Option<String> {
    let start = text[..at].rfind('\n').map_or(0, |n| n + 1);
    let line = &text[start..];
    let (key, _) = line.split_once('=')?;
    (start + key.len() < at).then(|| key.trim().to_string())
}

/// Every loader, with the folder of its shipped files.
const LOADERS: [(&str, Loader); 9] = [
    ("scenarios", |p| error(Scenario::load(p))),
    ("scenarios/grasp", |p| error(GraspScenario::load(p))),
    ("plans", |p| error(PlanFile::load(p))),
    ("profiles", |p| error(ProfileScenario::load(p))),
    ("faults", |p| error(FaultPlan::load(p))),
    ("hands/wrap", |p| error(WrapHand::load(p))),
    ("hands/lms", |p| error(LmsHandFile::load(p))),
    ("examples/circles", |p| error(CircleProblem::load(p))),
    ("examples/grasps", |p| {
        error(handctl_host_sim::runs::recognize::recognize(p))
    }),
];

/// What a mutation must lead to.
#[derive(Clone, Copy, PartialEq)]
enum Expect {
    /// Refused, the message naming the file and this key.
    RefusedNaming,
    /// Refused naming the file, or accepted (a deletion, a cut, an integer
    /// a field may hold: the value or its default is the file's meaning).
    Answered,
}

/// One mutated file: its text, the key of the line it changed, and what
/// it must lead to.
struct Mutation {
    text: String,
    key: Option<String>,
    expect: Expect,
}

/// The counts of one class of mutations.
#[derive(Default)]
struct Tally {
    tried: usize,
    refused: usize,
    accepted: usize,
    failures: Vec<String>,
}

/// Runs every mutation `mutate` makes of every shipped file through its
/// loader, beside the original (so that relative hand paths resolve).
fn run_class(class: &str, mutate: fn(&str) -> Vec<Mutation>) -> Tally {
    let mut tally = Tally::default();
    for (folder, load) in LOADERS {
        // Not the other classes' mutated files, written beside these.
        let shipped = toml_files(folder).into_iter().filter(|path| {
            !path
                .file_name()
                .is_some_and(|name| name.to_string_lossy().starts_with('.'))
        });
        for original in shipped {
            let text = std::fs::read_to_string(&original).unwrap();
            let name = format!(
                ".hostile-{class}-{}-{}",
                std::process::id(),
                original.file_name().unwrap().to_string_lossy()
            );
            let path: PathBuf = original.with_file_name(&name);
            for mutation in mutate(&text) {
                std::fs::write(&path, &mutation.text).unwrap();
                tally.tried += 1;
                let what = format!("{}: {:?}", original.display(), mutation.key);
                match load(&path) {
                    Some(message) => {
                        tally.refused += 1;
                        if !message.contains(&name) {
                            tally
                                .failures
                                .push(format!("{what}: the file unnamed: {message}"));
                        } else if mutation.expect == Expect::RefusedNaming
                            && let Some(key) = &mutation.key
                            && !message.contains(key.trim_matches('"'))
                        {
                            tally
                                .failures
                                .push(format!("{what}: the key unnamed: {message}"));
                        }
                    }
                    None => {
                        tally.accepted += 1;
                        if std::env::var_os("HOSTILE_SHOW_ACCEPTED").is_some() {
                            println!("{class}: accepted {what}");
                        }
                        if mutation.expect == Expect::RefusedNaming {
                            tally.failures.push(format!("{what}: accepted"));
                        }
                    }
                }
            }
            let _ = std::fs::remove_file(&path);
        }
    }
    println!(
        "{class}: {} files, {} refused, {} accepted",
        tally.tried, tally.refused, tally.accepted
    );
    tally
}

fn assert_class(class: &str, mutate: fn(&str) -> Vec<Mutation>) {
    let tally = run_class(class, mutate);
    assert!(tally.tried > 0, "{class}: no mutation tried");
    assert!(
        tally.failures.is_empty(),
        "{class}: {} of {}:\n{}",
        tally.failures.len(),
        tally.tried,
        tally.failures.join("\n")
    );
}

/// The lines of `text` that hold `key = value` outside a comment, with the
/// byte ranges of the key and of the value (to the line's end or comment);
/// a value that continues on the next line (an open array) is marked.
fn key_lines(text: &str) -> Vec<KeyLine> {
    let mut out = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        if let Some((key, value)) = code.split_once('=')
            && !key.trim().is_empty()
            && !key.contains(['[', '{', '"', ','])
        {
            let key_start = offset + key.len() - key.trim_start().len();
            let value_start = offset + key.len() + 1 + (value.len() - value.trim_start().len());
            let value_end = offset + code.trim_end().len();
            let opens = value.matches(['[', '{']).count();
            let closes = value.matches([']', '}']).count();
            out.push(KeyLine {
                key: key.trim().to_string(),
                key_range: (key_start, key_start + key.trim().len()),
                value_range: (value_start, value_end.max(value_start)),
                line_range: (offset, offset + line.len()),
                single_line: opens == closes,
            });
        }
        offset += line.len();
    }
    out
}

struct KeyLine {
    key: String,
    key_range: (usize, usize),
    value_range: (usize, usize),
    line_range: (usize, usize),
    single_line: bool,
}

fn replace(text: &str, (start, end): (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &text[..start], &text[end..])
}

#[test]
fn every_float_of_every_input_file_as_nan_or_infinity_is_refused_naming_its_key() {
    assert_class("float as NaN or infinity", |text| {
        floats(text)
            .into_iter()
            .flat_map(|range| {
                ["nan", "inf", "-inf"].map(|bad| Mutation {
                    text: replace(text, range, bad),
                    key: key_of(text, range.0),
                    expect: Expect::RefusedNaming,
                })
            })
            .collect()
    });
}

#[test]
fn every_key_misspelt_is_refused_naming_it() {
    assert_class("key misspelt", |text| {
        key_lines(text)
            .into_iter()
            .map(|line| {
                // Refused as an unknown field (`from_s_x`) or, in a tagged
                // table that reads its fields first, as a missing one
                // (`from_s`): either message holds the key as written.
                Mutation {
                    text: replace(text, line.key_range, &format!("{}_x", line.key)),
                    key: Some(line.key),
                    expect: Expect::RefusedNaming,
                }
            })
            .collect()
    });
}

#[test]
fn every_value_of_the_wrong_type_is_refused_naming_its_key() {
    assert_class("value of the wrong type", |text| {
        key_lines(text)
            .into_iter()
            .filter(|line| line.single_line)
            .flat_map(|line| {
                let value = &text[line.value_range.0..line.value_range.1];
                // A string where anything else was, a number where a string
                // or a table was, a table where a number or an array was.
                let wrong: &[&str] = if value.starts_with('"') {
                    &["7", "[]"]
                } else if value.starts_with('[') || value.starts_with('{') {
                    &["\"x\"", "7"]
                } else if value == "true" || value == "false" {
                    &["\"x\"", "1"]
                } else {
                    &["\"x\"", "{}", "[1.0, 2.0]"]
                };
                wrong
                    .iter()
                    .map(|bad| Mutation {
                        text: replace(text, line.value_range, bad),
                        key: Some(line.key.clone()),
                        expect: Expect::RefusedNaming,
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    });
}

#[test]
fn every_integer_out_of_range_is_refused_or_held_by_its_type() {
    assert_class("integer at its type's limits", |text| {
        key_lines(text)
            .into_iter()
            .filter(|line| {
                let value = &text[line.value_range.0..line.value_range.1];
                !value.is_empty() && value.bytes().all(|b| b.is_ascii_digit() || b == b'_')
            })
            .flat_map(|line| {
                [
                    ("-1", Expect::Answered),
                    ("0", Expect::Answered),
                    ("4294967296", Expect::Answered),
                    // Beyond every integer type TOML has.
                    ("99999999999999999999", Expect::RefusedNaming),
                ]
                .map(|(bad, expect)| Mutation {
                    text: replace(text, line.value_range, bad),
                    key: Some(line.key.clone()),
                    expect,
                })
            })
            .collect()
    });
}

#[test]
fn every_line_deleted_is_refused_or_takes_its_default() {
    assert_class("line deleted", |text| {
        key_lines(text)
            .into_iter()
            .filter(|line| line.single_line)
            .map(|line| Mutation {
                text: replace(text, line.line_range, ""),
                key: Some(line.key.clone()),
                expect: Expect::Answered,
            })
            .collect()
    });
}

#[test]
fn every_file_cut_short_is_refused_or_takes_its_defaults() {
    assert_class("file cut short", |text| {
        let mut cuts: Vec<usize> = text.match_indices('\n').map(|(at, _)| at + 1).collect();
        // And in the middle of each tenth line.
        cuts.extend(
            text.match_indices('\n')
                .step_by(10)
                .filter_map(|(at, _)| text[..at].rfind('=').map(|eq| eq + 2))
                .filter(|&at| text.is_char_boundary(at)),
        );
        cuts.into_iter()
            .filter(|&at| at < text.len())
            .map(|at| Mutation {
                text: text[..at].to_string(),
                key: key_of(text, at.saturating_sub(1)),
                expect: Expect::Answered,
            })
            .collect()
    });
}
