//! Any text as each of the simulator's TOML files (fault plans too): every loader answers
//! with a value or a `ConfigError` naming the file and the field, never a
//! panic. The loaders read files (hands are named relative to their
//! scenario), so the input is written to one scratch file per process.
#![no_main]

use handctl_host_sim::files::circles::CircleProblem;
use handctl_host_sim::files::faults::FaultPlan;
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::files::hand::Hand;
use handctl_host_sim::files::lms_hand::LmsHandFile;
use handctl_host_sim::files::plan::PlanFile;
use handctl_host_sim::files::profile::ProfileScenario;
use handctl_host_sim::files::scenario::Scenario;
use handctl_host_sim::files::wrap_hand::WrapHand;
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

fn scratch() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        std::env::temp_dir().join(format!("handctl-fuzz-{}.toml", std::process::id()))
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = scratch();
    let _ = Hand::parse(path, text);
    let _ = FaultPlan::parse(path, text);
    if std::fs::write(path, text).is_err() {
        return;
    }
    let _ = Scenario::load(path);
    let _ = GraspScenario::load(path);
    let _ = ProfileScenario::load(path);
    let _ = PlanFile::load(path);
    let _ = LmsHandFile::load(path);
    let _ = WrapHand::load(path);
    let _ = CircleProblem::load(path);
});
