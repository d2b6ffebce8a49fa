//! `handctl bench target`: what the shipped firmware costs on the target.
//!
//! Every scenario of the simulator runs against the release ELF in QEMU
//! `mps2-an386` with `-icount shift=0`: one instruction is one nanosecond
//! of virtual time, and the firmware's cycle counter (SysTick at 25 MHz)
//! ticks every [`INSTRUCTIONS_PER_TICK`] instructions. After each scenario
//! the bench asks the controller for its cost table (`CostRequest`) and the
//! firmware for its stack high-water mark; then it probes the per-frame and
//! per-finger stages on their own (1 000 calls each), and reads the ELF's
//! sections for the flash and static RAM. Every figure is checked against
//! its budget.
//!
//! The ELF measured is the ELF that ships: the meter and the probes are part
//! of it, and cost about 20 instructions per metered stage.
//!
//! Resolution: a call is measured to one tick (40 instructions); the worst
//! case is reported as the measured ticks times 40 and checked against the
//! budget with one more tick, so a budget that holds holds for certain.
//! Means over many calls are exact to well under a tick.

use crate::files::grasp::GraspScenario;
use crate::files::plan::PlanFile;
use crate::files::profile::ProfileScenario;
use crate::files::scenario::Scenario;
use crate::target::Target;
use crate::target::qemu::{Qemu, QemuClock, QemuOptions};
use anyhow::{Context, Result, bail};
use handctl_core::cost::Stage;
use handctl_core::wire::NodeId;
use handctl_core::wire::{CostAction, CostRequest, Encoder, Footprint, Message};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Instructions per tick of the firmware's counter under `-icount shift=0`
/// (1 ns per instruction, SysTick at 25 MHz).
pub const INSTRUCTIONS_PER_TICK: u64 = 40;

/// Calls of each probe.
pub const PROBE_CALLS: u16 = 1000;

/// The budgets (instructions or bytes).
pub mod budget {
    /// A whole 50 Hz step of any mode, worst case.
    pub const STEP: u64 = 100_000;
    /// The joints and tip of one finger, exact wrap model.
    pub const JOINT_MODEL: u64 = 1_500;
    /// The same from the surrogate.
    pub const SURROGATE: u64 = 200;
    /// Planning one grasp (posture and trajectory), over all its slices.
    /// 5 000 000 until the global search (docs/planner.md): its scan and
    /// second local search cost the inclined plan 8.2 M, where the search
    /// from one start missed the global minimum of about half of the plans
    /// and found no posture at all for an object nearer the palm than its
    /// thickness. 10 000 000 until every phalanx's capsule was kept clear
    /// of the object and each finger's closing certified clear (13.3 M for
    /// the parallel plan).
    pub const PLANNING: u64 = 15_000_000;
    /// The planning in one profile period's idle time: 20 ms at the
    /// F446's 180 MHz are 3.6 M cycles; this leaves the step its 100 000
    /// and a third of the rest for flash wait states and the bus.
    pub const PLANNING_PERIOD: u64 = 2_500_000;
    /// From a plan's request to its first streamed sample, ms: five
    /// profile periods.
    pub const FIRST_SAMPLE_MS: u64 = 100;
    /// Flash: text and read-only data (and the vector table). 128 KiB
    /// until the settings over the bus (6 KiB); the board the firmware
    /// ships for has 256 KiB of program flash ([`F446_FLASH`]), of which
    /// this keeps five eighths for the emulated build.
    pub const FLASH: u64 = 160 * 1024;
    /// Statically allocated RAM.
    pub const STATIC_RAM: u64 = 16 * 1024;
    /// The stack's high-water mark.
    pub const STACK: u64 = 16 * 1024;
    /// The NUCLEO-F446RE's program flash: sectors 0-5 (its `memory.x`;
    /// sectors 6 and 7 are the calibration store).
    pub const F446_FLASH: u64 = 256 * 1024;
    /// The NUCLEO-F446RE's static RAM: half its 128 KiB, the rest for the
    /// stack and what comes.
    pub const F446_STATIC_RAM: u64 = 64 * 1024;
}

/// A real board whose release ELF the bench sizes beside the emulated
/// board's. It runs no scenario: the instruction counts are measured on the
/// emulated M4F, the same core with the same compiler flags and the same
/// application (docs/performance.md).
#[derive(Clone, Copy, Debug)]
pub struct Board {
    /// Its name in the report.
    pub name: &'static str,
    /// Its binary's file name.
    pub binary: &'static str,
    /// Its flash budget, bytes.
    pub flash: u64,
    /// Its static RAM budget, bytes.
    pub static_ram: u64,
}

/// The real boards the bench knows.
pub const BOARDS: [Board; 1] = [Board {
    name: "NUCLEO-F446RE",
    binary: "handctl-nucleo-f446re",
    flash: budget::F446_FLASH,
    static_ram: budget::F446_STATIC_RAM,
}];

/// A real board's ELF and its sizes.
#[derive(Clone, Debug, Serialize)]
pub struct BoardSize {
    /// The board ([`Board::name`]).
    pub board: String,
    /// Its ELF.
    pub elf: String,
    /// Its sizes.
    pub size: SizeReport,
}

/// The board of the ELF at `path`, by its file name.
pub fn board_of(path: &Path) -> Result<Board> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    BOARDS
        .iter()
        .find(|board| board.binary == name)
        .copied()
        .with_context(|| {
            format!(
                "{}: not a board's release ELF (known: {})",
                path.display(),
                BOARDS.map(|b| b.binary).join(", ")
            )
        })
}

/// One stage's cost in one run.
#[derive(Clone, Debug, Serialize)]
pub struct StageFigures {
    /// The stage's name ([`Stage::name`]).
    pub stage: String,
    /// Calls.
    pub calls: u64,
    /// Mean instructions per call.
    pub mean_instructions: f64,
    /// The longest call, instructions (measured ticks times 40).
    pub max_instructions: u64,
    /// All calls, instructions.
    pub total_instructions: u64,
}

/// The stack and static memory after a run.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FootprintFigures {
    /// Deepest stack use, bytes.
    pub stack_peak_bytes: u64,
    /// The stack's size, bytes.
    pub stack_size_bytes: u64,
    /// Static RAM, bytes.
    pub static_ram_bytes: u64,
}

/// One scenario on the target.
#[derive(Clone, Debug, Serialize)]
pub struct ScenarioCosts {
    /// What ran (`sim`, `profile`, `grasp`, `plan`) and its file.
    pub scenario: String,
    /// The scenario's own checks passed.
    pub passed: bool,
    /// Metered stages that ran.
    pub stages: Vec<StageFigures>,
    /// Memory after the run.
    pub footprint: Option<FootprintFigures>,
    /// A plan's time from its request to its first streamed sample, ms of
    /// the controller's clock (the plan files only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_sample_ms: Option<u64>,
}

/// The ELF's sizes.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct SizeReport {
    /// `.vector_table`, bytes.
    pub vector_table: u64,
    /// `.text`, bytes.
    pub text: u64,
    /// `.rodata`, bytes.
    pub rodata: u64,
    /// `.data` (in flash and in RAM), bytes.
    pub data: u64,
    /// `.bss`, bytes.
    pub bss: u64,
    /// `.uninit`, bytes.
    pub uninit: u64,
    /// Everything in flash, bytes.
    pub flash: u64,
    /// Everything statically in RAM, bytes.
    pub static_ram: u64,
    /// Software double-precision routines linked ([`SOFT_DOUBLE_ROUTINES`]):
    /// the M4F's FPU is single precision, each of them costs flash (the
    /// division alone 0.9 KiB) and tens to hundreds of instructions a call,
    /// and the models promise none (`handctl_models::real`). Budget 0.
    pub soft_double_routines: u64,
}

/// The compiler's software `f64` arithmetic, comparisons and integer
/// conversions (the Arm run-time ABI's names and the generic ones). The
/// conversions between `f32` and `f64` (`__aeabi_f2d`, `__aeabi_d2f`) are
/// not among them: solver options and error reports are `f64` values read
/// or written once, not computed in.
pub const SOFT_DOUBLE_ROUTINES: [&str; 36] = [
    "__aeabi_dadd",
    "__aeabi_dsub",
    "__aeabi_drsub",
    "__aeabi_dmul",
    "__aeabi_ddiv",
    "__aeabi_dneg",
    "__aeabi_dcmpeq",
    "__aeabi_dcmplt",
    "__aeabi_dcmple",
    "__aeabi_dcmpge",
    "__aeabi_dcmpgt",
    "__aeabi_dcmpun",
    "__aeabi_cdcmpeq",
    "__aeabi_cdcmple",
    "__aeabi_cdrcmple",
    "__aeabi_d2iz",
    "__aeabi_d2uiz",
    "__aeabi_d2lz",
    "__aeabi_d2ulz",
    "__aeabi_i2d",
    "__aeabi_ui2d",
    "__aeabi_l2d",
    "__aeabi_ul2d",
    "__adddf3",
    "__subdf3",
    "__muldf3",
    "__divdf3",
    "__unorddf2",
    "__gedf2",
    "__ledf2",
    "__fixdfsi",
    "__fixunsdfsi",
    "__floatsidf",
    "__floatunsidf",
    "__floatdidf",
    "__floatundidf",
];

/// One budget and whether it holds.
#[derive(Clone, Debug, Serialize)]
pub struct BudgetCheck {
    /// What is bounded.
    pub what: String,
    /// The worst value found (instructions or bytes), upper bound.
    pub worst: u64,
    /// Where it was found.
    pub at: String,
    /// The budget.
    pub budget: u64,
    /// `worst <= budget`.
    pub holds: bool,
}

/// Everything `handctl bench target` measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// The ELF.
    pub elf: String,
    /// Instructions per counter tick.
    pub instructions_per_tick: u64,
    /// Each scenario's costs.
    pub scenarios: Vec<ScenarioCosts>,
    /// The probes, [`PROBE_CALLS`] calls each.
    pub probes: Vec<StageFigures>,
    /// The ELF's sizes.
    pub size: SizeReport,
    /// The real boards' sizes.
    pub boards: Vec<BoardSize>,
    /// Every budget.
    pub budgets: Vec<BudgetCheck>,
    /// Every budget holds and every scenario passed.
    pub passed: bool,
}

/// The scenarios the bench runs: the simulator's default, the profile
/// scenario, every grasp scenario and every plan file of the repository.
pub fn scenario_files(root: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for dir in ["scenarios/grasp", "plans"] {
        let mut found: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .with_context(|| format!("reading {dir}"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        found.sort();
        files.extend(found);
    }
    Ok(files)
}

fn launch(elf: &Path, program: &str) -> Result<Qemu> {
    let options = QemuOptions {
        program: program.into(),
        clock: QemuClock::Virtual,
        ..QemuOptions::default()
    };
    Qemu::launch(elf, &options).with_context(|| format!("starting {}", elf.display()))
}

/// The cost table and footprint the controller reports now: the requests,
/// then steps of 20 ms of virtual time after the firmware's last one until
/// the footprint (the report's last frame) has come, 50 at most.
fn collect(
    target: &mut Qemu,
    encoder: &mut Encoder,
    action: CostAction,
) -> Result<(BTreeMap<u8, StageFigures>, Option<FootprintFigures>)> {
    let mut raw: BTreeMap<u8, (u64, u64, u64)> = BTreeMap::new();
    if let CostAction::Probe { .. } = action {
        target.send(&encoder.encode(&CostRequest { action }.into()))?;
    }
    target.send(
        &encoder.encode(
            &CostRequest {
                action: CostAction::Report,
            }
            .into(),
        ),
    )?;
    let mut footprint = None;
    let start = target.last_step();
    'steps: for k in 1..=50u32 {
        target.advance(start + Duration::from_millis(20) * k)?;
        while let Some(frame) = target.receive(Duration::ZERO)? {
            match Message::parse(&frame, NodeId::DEFAULT) {
                Ok((Message::StageCostReport(r), _)) => {
                    let entry = raw.entry(r.stage.code()).or_default();
                    entry.0 = u64::from(r.calls);
                    entry.1 = u64::from(r.max_ticks);
                }
                Ok((Message::StageTotalReport(r), _)) => {
                    raw.entry(r.stage.code()).or_default().2 = r.total_ticks;
                }
                Ok((
                    Message::Footprint(Footprint {
                        stack_peak,
                        stack_size,
                        static_ram,
                    }),
                    _,
                )) => {
                    footprint = Some(FootprintFigures {
                        stack_peak_bytes: u64::from(stack_peak),
                        stack_size_bytes: u64::from(stack_size),
                        static_ram_bytes: u64::from(static_ram),
                    });
                    break 'steps;
                }
                _ => {}
            }
        }
    }
    if footprint.is_none() {
        bail!("the firmware did not answer the cost report within 1 s of virtual time");
    }
    let figures = raw
        .into_iter()
        .filter_map(|(code, (calls, max, total))| {
            let stage = Stage::from_code(code)?;
            Some((
                code,
                StageFigures {
                    stage: stage.name().into(),
                    calls,
                    mean_instructions: if calls == 0 {
                        0.0
                    } else {
                        (total * INSTRUCTIONS_PER_TICK) as f64 / calls as f64
                    },
                    max_instructions: max * INSTRUCTIONS_PER_TICK,
                    total_instructions: total * INSTRUCTIONS_PER_TICK,
                },
            ))
        })
        .collect();
    Ok((figures, footprint))
}

fn reset(target: &mut Qemu, encoder: &mut Encoder) -> Result<()> {
    target.send(
        &encoder.encode(
            &CostRequest {
                action: CostAction::Reset,
            }
            .into(),
        ),
    )?;
    Ok(())
}

/// Runs one scenario file (or the built-in simulation with `None`) on a
/// fresh firmware and reads its costs.
/// What the bench changes in the grasp scenarios it runs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GraspOverrides {
    /// [`GraspScenario::frame_loss`] (0: as shipped, no loss).
    pub frame_loss: f64,
    /// [`GraspScenario::frame_loss_burst`] (`None`: each frame on its own).
    pub frame_loss_burst: Option<f64>,
    /// [`GraspScenario::seed`], if not the file's.
    pub seed: Option<u64>,
}

/// The faults a lossy stream raises by itself: the counter's jumps, the
/// input timeout over a long gap and its reset, a held pose.
const LOSS_FAULTS: [&str; 4] = [
    "sequence-error",
    "input-timeout",
    "error-reset",
    "tracking-held",
];

fn run_scenario(
    elf: &Path,
    program: &str,
    file: Option<&Path>,
    grasp: GraspOverrides,
) -> Result<ScenarioCosts> {
    let is_plan =
        file.is_some_and(|p| p.parent().and_then(Path::file_name) == Some("plans".as_ref()));
    let mut encoder = Encoder::new(NodeId::DEFAULT);
    let mut first_sample_ms = None;
    let (name, passed, mut target) = match file {
        None => {
            let scenario = Scenario::builtin()?;
            let mut target = launch(elf, program)?;
            let report = crate::runs::sim::run(&scenario, &mut target, None, &mut |_, _| true)?;
            (
                "sim (built-in exoskeleton scenario)".to_string(),
                report.passed,
                target,
            )
        }
        Some(path) if !is_plan => {
            let mut scenario = GraspScenario::load(path)?;
            scenario.frame_loss = grasp.frame_loss;
            scenario.frame_loss_burst = grasp.frame_loss_burst;
            if let Some(seed) = grasp.seed {
                scenario.seed = seed;
            }
            let mut target = launch(elf, program)?;
            let report = crate::runs::grasp::run::run_scenario(&scenario, &mut target, None)?;
            // A grasp run passes its own tracking checks separately (the
            // orientation target is a known miss); for the bench it must
            // have tracked every step, under loss with at most two held
            // (the loss test's rule) and no fault but the loss's own.
            let tracked = if scenario.frame_loss > 0.0 {
                report.held_steps <= 2
                    && (report.faults.iter()).all(|f| LOSS_FAULTS.contains(&f.as_str()))
            } else {
                report.held_steps == 0 && report.faults.is_empty()
            };
            let mut name = format!("grasp {}", path.display());
            if scenario.frame_loss > 0.0 {
                name.push_str(&format!(" at {:.0} % loss", scenario.frame_loss * 100.0));
                if let Some(burst) = scenario.frame_loss_burst {
                    name.push_str(&format!(" in bursts of {burst} frames"));
                }
                name.push_str(&format!(", seed {}", scenario.seed));
            }
            (name, tracked, target)
        }
        Some(path) => {
            let plan = PlanFile::load(path)?;
            let mut target = launch(elf, program)?;
            let report = crate::runs::plan::run(&plan, &mut target, None)?;
            first_sample_ms = Some((report.first_sample_s * 1e3).round() as u64);
            (format!("plan {}", path.display()), report.passed, target)
        }
    };
    let (stages, footprint) = collect(&mut target, &mut encoder, CostAction::Report)?;
    Ok(ScenarioCosts {
        scenario: name,
        passed,
        stages: stages.into_values().collect(),
        footprint,
        first_sample_ms,
    })
}

fn run_profile(elf: &Path, program: &str) -> Result<ScenarioCosts> {
    let mut encoder = Encoder::new(NodeId::DEFAULT);
    let scenario = ProfileScenario::builtin()?;
    let mut target = launch(elf, program)?;
    let report = crate::runs::profile::run(&scenario, &mut target)?;
    let (stages, footprint) = collect(&mut target, &mut encoder, CostAction::Report)?;
    Ok(ScenarioCosts {
        scenario: "profile (built-in)".into(),
        passed: report.passed,
        stages: stages.into_values().collect(),
        footprint,
        first_sample_ms: None,
    })
}

/// The probed stages, in report order.
pub const PROBES: [Stage; 6] = [
    Stage::Decode,
    Stage::Encode,
    Stage::Calibration,
    Stage::Kinematics,
    Stage::JointModel,
    Stage::Surrogate,
];

/// Idle mode for one second of exoskeleton samples (decoded, calibrated,
/// supervised, nothing commanded), then the probes on the same firmware.
fn run_probes(
    elf: &Path,
    program: &str,
) -> Result<(ScenarioCosts, Vec<StageFigures>, Option<FootprintFigures>)> {
    use crate::exoskeleton::Exoskeleton;
    use handctl_core::wire::{Mode, ModeCommand};
    let mut encoder = Encoder::new(NodeId::DEFAULT);
    let mut target = launch(elf, program)?;
    target.send(&encoder.encode(&ModeCommand { mode: Mode::Idle }.into()))?;
    let samples = 50u32;
    let mut exoskeleton = Exoskeleton::new();
    for k in 0..samples {
        for frame in exoskeleton.frames(&[2048 + (k % 7) as u16; 16]) {
            target.send(&frame)?;
        }
        target.advance(Duration::from_millis(20 * u64::from(k + 1)))?;
        while target.receive(Duration::ZERO)?.is_some() {}
    }
    let (stages, footprint) = collect(&mut target, &mut encoder, CostAction::Report)?;
    let idle = ScenarioCosts {
        scenario: format!("idle ({samples} samples of the exoskeleton)"),
        passed: stages.values().any(|f| f.stage == Stage::StepIdle.name()),
        stages: stages.into_values().collect(),
        footprint,
        first_sample_ms: None,
    };
    let mut probes = Vec::new();
    let mut footprint = None;
    for stage in PROBES {
        reset(&mut target, &mut encoder)?;
        let (figures, fp) = collect(
            &mut target,
            &mut encoder,
            CostAction::Probe {
                stage,
                repetitions: PROBE_CALLS,
            },
        )?;
        footprint = fp;
        let Some(f) = figures.get(&stage.code()) else {
            bail!("the firmware recorded no {} probe", stage.name());
        };
        probes.push(f.clone());
    }
    Ok((idle, probes, footprint))
}

/// The sizes of `elf`'s allocated sections, read with `object`: what is in
/// flash (every allocated section with contents outside RAM, and `.data`'s
/// load image) and what is statically in RAM (every allocated section at a
/// RAM address); and the software `f64` routines its symbol table defines.
pub fn elf_sizes(elf: &Path) -> Result<SizeReport> {
    use object::{Object, ObjectSection, SectionFlags, SectionKind};
    let bytes = std::fs::read(elf).with_context(|| format!("reading {}", elf.display()))?;
    let file = object::File::parse(&*bytes)
        .with_context(|| format!("{} is not an ELF object", elf.display()))?;
    if file.format() != object::BinaryFormat::Elf || file.is_64() || !file.is_little_endian() {
        bail!("{} is not a 32-bit little-endian ELF", elf.display());
    }
    let mut size = SizeReport::default();
    for section in file.sections() {
        let allocated = match section.flags() {
            // SHF_ALLOC: the section takes memory at run time.
            SectionFlags::Elf { sh_flags, .. } => sh_flags.0 & object::elf::SHF_ALLOC.0 != 0,
            _ => false,
        };
        let len = section.size();
        if !allocated || len == 0 {
            continue;
        }
        let name = section
            .name()
            .with_context(|| format!("{}: a section name", elf.display()))?;
        match name {
            ".vector_table" => size.vector_table += len,
            ".text" => size.text += len,
            ".rodata" => size.rodata += len,
            ".data" => size.data += len,
            ".bss" => size.bss += len,
            ".uninit" => size.uninit += len,
            _ => {}
        }
        let in_ram = section.address() >= 0x2000_0000;
        let has_contents = section.kind() != SectionKind::UninitializedData;
        if has_contents && (!in_ram || name == ".data") {
            size.flash += len;
        }
        if in_ram {
            size.static_ram += len;
        }
    }
    size.soft_double_routines = defined(&file, &SOFT_DOUBLE_ROUTINES).len() as u64;
    Ok(size)
}

/// Which of `names` the ELF at `elf` defines (its symbol table), sorted.
pub fn linked_routines(elf: &Path, names: &[&str]) -> Result<Vec<String>> {
    let bytes = std::fs::read(elf).with_context(|| format!("reading {}", elf.display()))?;
    let file = object::File::parse(&*bytes)
        .with_context(|| format!("{} is not an ELF object", elf.display()))?;
    Ok(defined(&file, names))
}

fn defined(file: &object::File<'_>, names: &[&str]) -> Vec<String> {
    use object::{Object, ObjectSymbol};
    let mut found: Vec<String> = file
        .symbols()
        .filter(|symbol| symbol.is_definition())
        .filter_map(|symbol| symbol.name().ok())
        .filter(|name| names.contains(name))
        .map(String::from)
        .collect();
    found.sort_unstable();
    found.dedup();
    found
}

fn check(what: &str, worst: u64, at: &str, budget: u64) -> BudgetCheck {
    BudgetCheck {
        what: what.into(),
        worst,
        at: at.into(),
        budget,
        holds: worst <= budget,
    }
}

/// Runs everything (or, with `only`, the scenarios whose name contains it,
/// and the probes) and checks the budgets.
pub fn run(
    root: &Path,
    elf: &Path,
    board_elves: &[PathBuf],
    program: &str,
    only: Option<&str>,
    grasp: GraspOverrides,
    progress: &mut dyn FnMut(&str),
) -> Result<BenchReport> {
    let mut boards = Vec::new();
    for path in board_elves {
        let board = board_of(path)?;
        boards.push((board, path, elf_sizes(path)?));
    }
    let wanted = |name: &str| only.is_none_or(|o| name.contains(o));
    let mut scenarios = Vec::new();
    if wanted("sim (built-in)") {
        progress("sim (built-in)");
        scenarios.push(run_scenario(elf, program, None, grasp)?);
    }
    if wanted("profile (built-in)") {
        progress("profile (built-in)");
        scenarios.push(run_profile(elf, program)?);
    }
    for file in scenario_files(root)? {
        let relative = file.strip_prefix(root).unwrap_or(&file).to_path_buf();
        if !wanted(&relative.display().to_string()) {
            continue;
        }
        progress(&relative.display().to_string());
        let mut costs = run_scenario(elf, program, Some(&file), grasp)?;
        costs.scenario = costs
            .scenario
            .replace(&file.display().to_string(), &relative.display().to_string());
        scenarios.push(costs);
    }
    progress("idle and probes");
    let (idle, probes, probe_footprint) = run_probes(elf, program)?;
    scenarios.push(idle);
    let size = elf_sizes(elf)?;
    let tick = INSTRUCTIONS_PER_TICK;
    let mut budgets = Vec::new();
    // Worst over every scenario, one tick added for the resolution.
    for (stage, limit) in [
        (Stage::StepIdle, budget::STEP),
        (Stage::StepExoskeleton, budget::STEP),
        (Stage::StepProfile, budget::STEP),
        (Stage::Planning, budget::PLANNING),
        (Stage::PlanningPeriod, budget::PLANNING_PERIOD),
    ] {
        let worst = scenarios
            .iter()
            .flat_map(|s| s.stages.iter().map(move |f| (s, f)))
            .filter(|(_, f)| f.stage == stage.name())
            .max_by_key(|(_, f)| f.max_instructions);
        if let Some((s, f)) = worst {
            budgets.push(check(
                stage.name(),
                f.max_instructions + tick,
                &s.scenario,
                limit,
            ));
        }
    }
    for (stage, limit) in [
        (Stage::JointModel, budget::JOINT_MODEL),
        (Stage::Surrogate, budget::SURROGATE),
    ] {
        if let Some(f) = probes.iter().find(|f| f.stage == stage.name()) {
            budgets.push(check(
                stage.name(),
                f.max_instructions + tick,
                "probe",
                limit,
            ));
        }
    }
    let first_sample = scenarios
        .iter()
        .filter_map(|s| s.first_sample_ms.map(|ms| (s, ms)))
        .max_by_key(|(_, ms)| *ms);
    if let Some((s, ms)) = first_sample {
        budgets.push(check(
            "time to first sample (ms)",
            ms,
            &s.scenario,
            budget::FIRST_SAMPLE_MS,
        ));
    }
    budgets.push(check("flash (bytes)", size.flash, "ELF", budget::FLASH));
    budgets.push(check(
        "static RAM (bytes)",
        size.static_ram,
        "ELF",
        budget::STATIC_RAM,
    ));
    budgets.push(check(
        "software f64 routines linked",
        size.soft_double_routines,
        "ELF",
        0,
    ));
    for (board, _, size) in &boards {
        let what = |figure: &str| format!("{} {figure} (bytes)", board.name);
        budgets.push(check(&what("flash"), size.flash, "ELF", board.flash));
        budgets.push(check(
            &what("static RAM"),
            size.static_ram,
            "ELF",
            board.static_ram,
        ));
        budgets.push(check(
            &format!("{} software f64 routines linked", board.name),
            size.soft_double_routines,
            "ELF",
            0,
        ));
    }
    let stack = scenarios
        .iter()
        .filter_map(|s| s.footprint.map(|f| (s.scenario.clone(), f)))
        .chain(probe_footprint.map(|f| ("probes".to_string(), f)))
        .max_by_key(|(_, f)| f.stack_peak_bytes);
    if let Some((at, f)) = stack {
        budgets.push(check(
            "stack high-water mark (bytes)",
            f.stack_peak_bytes,
            &at,
            budget::STACK,
        ));
    }
    // A full run measures every budgeted figure: one that no scenario
    // produced is a failure, not a silent gap.
    if only.is_none() {
        let budgeted = [
            (Stage::StepIdle.name(), budget::STEP),
            (Stage::StepExoskeleton.name(), budget::STEP),
            (Stage::StepProfile.name(), budget::STEP),
            (Stage::Planning.name(), budget::PLANNING),
            (Stage::PlanningPeriod.name(), budget::PLANNING_PERIOD),
            ("time to first sample (ms)", budget::FIRST_SAMPLE_MS),
            (Stage::JointModel.name(), budget::JOINT_MODEL),
            (Stage::Surrogate.name(), budget::SURROGATE),
            ("stack high-water mark (bytes)", budget::STACK),
        ];
        for (what, limit) in budgeted {
            if !budgets.iter().any(|b| b.what == what) {
                budgets.push(BudgetCheck {
                    what: what.into(),
                    worst: 0,
                    at: "not measured".into(),
                    budget: limit,
                    holds: false,
                });
            }
        }
    }
    let passed = budgets.iter().all(|b| b.holds) && scenarios.iter().all(|s| s.passed);
    Ok(BenchReport {
        elf: elf.display().to_string(),
        instructions_per_tick: tick,
        scenarios,
        probes,
        size,
        boards: boards
            .into_iter()
            .map(|(board, path, size)| BoardSize {
                board: board.name.into(),
                elf: path.display().to_string(),
                size,
            })
            .collect(),
        budgets,
        passed,
    })
}
