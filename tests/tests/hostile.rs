//! Every float of every shipped input file, one at a time, replaced by NaN
//! (and by an infinity): each loader refuses the file with an error naming
//! it and the key of the line, never a panic and never a silent run.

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

#[test]
fn every_float_of_every_input_file_as_nan_or_infinity_is_refused_naming_its_key() {
    let loaders: [(&str, Loader); 9] = [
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
    let (mut tried, mut unnamed) = (0usize, Vec::new());
    for (folder, load) in loaders {
        for original in toml_files(folder) {
            let text = std::fs::read_to_string(&original).unwrap();
            // Beside the original, so that relative hand paths resolve.
            let name = format!(
                ".hostile-{}-{}",
                std::process::id(),
                original.file_name().unwrap().to_string_lossy()
            );
            let path: PathBuf = original.with_file_name(&name);
            for (start, end) in floats(&text) {
                for bad in ["nan", "inf", "-inf"] {
                    let mutated = format!("{}{bad}{}", &text[..start], &text[end..]);
                    std::fs::write(&path, &mutated).unwrap();
                    tried += 1;
                    let message = load(&path).unwrap_or_else(|| {
                        let _ = std::fs::remove_file(&path);
                        panic!(
                            "{}: {bad} at byte {start} ({:?}) accepted",
                            original.display(),
                            key_of(&text, start)
                        )
                    });
                    assert!(message.contains(&name), "{message}");
                    if let Some(key) = key_of(&text, start)
                        && !message.contains(&key)
                    {
                        unnamed.push(format!("{}: {key} = {bad}: {message}", original.display()));
                    }
                }
            }
            let _ = std::fs::remove_file(&path);
        }
    }
    println!("{tried} files with a NaN or an infinity, each refused");
    assert!(
        unnamed.is_empty(),
        "errors not naming their key:\n{}",
        unnamed.join("\n")
    );
}
