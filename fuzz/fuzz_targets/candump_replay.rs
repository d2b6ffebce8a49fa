//! Any bytes as a candump log for `handctl replay`: the reader answers with
//! entries or an error naming the line (never a panic, never an unbounded
//! allocation), and a log it accepts replays into the controller in time
//! bounded by its entries, whatever its timestamps (silences shortened,
//! entries out of order at their predecessor's instant).
#![no_main]

use handctl_core::controller::ControllerConfig;
use handctl_host_sim::files::candump::read_log;
use handctl_host_sim::runs::replay::replay;
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

fn scratch() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        std::env::temp_dir().join(format!("handctl-fuzz-{}.log", std::process::id()))
    })
}

fuzz_target!(|data: &[u8]| {
    let path = scratch();
    if std::fs::write(path, data).is_err() {
        return;
    }
    match read_log(path) {
        Ok(entries) => {
            let report = replay(&entries, ControllerConfig::default(), None);
            assert_eq!(report.entries, entries.len());
        }
        Err(error) => {
            // The error names the file.
            assert!(error.to_string().contains("handctl-fuzz-"));
        }
    }
});
