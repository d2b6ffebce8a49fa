//! `handctl`: run the hand controller against a virtual exoskeleton, expose
//! it as an SLCAN device, or replay a candump log.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use handctl_core::calibration::Calibration;
use handctl_core::circles::RootOptions;
use handctl_core::controller::ControllerConfig;
use handctl_host_sim::candump::{self, FrameLog};
use handctl_host_sim::circles_file::CircleProblem;
use handctl_host_sim::grasp::{self, scenario::GraspScenario};
use handctl_host_sim::hand::Hand;
use handctl_host_sim::profile_run::{self, ProfileScenario};
use handctl_host_sim::replay;
use handctl_host_sim::scenario::Scenario;
use handctl_host_sim::sim;
use handctl_host_sim::target::Target;
use handctl_host_sim::target::inproc::InProcess;
use handctl_host_sim::target::qemu::{self, Qemu, QemuOptions};
use handctl_host_sim::transport::slcan_tcp::{ServeOptions, serve_controller};
use handctl_host_sim::wrap_hand::WrapHand;
use handctl_host_sim::{plot, validation};
use std::net::TcpListener;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Parser)]
#[command(
    name = "handctl",
    version,
    about = "Hand controller simulator: virtual exoskeleton, CAN transports, firmware in QEMU"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TargetKind {
    /// The core's controller in this process, on simulated time.
    Inproc,
    /// The release firmware ELF in QEMU mps2-an386, over SLCAN on its UART.
    Qemu,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (default: the built-in open-close) and check every joint command.
    Sim {
        /// Scenario TOML file; the built-in scenarios/open-close.toml when absent.
        scenario: Option<PathBuf>,
        /// Where the controller runs.
        #[arg(long, value_enum, default_value = "inproc")]
        target: TargetKind,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Write every frame, both directions, to this candump log.
        #[arg(long)]
        log: Option<PathBuf>,
        /// Firmware ELF for --target qemu (default: build firmware/ in release and use it).
        #[arg(long)]
        elf: Option<PathBuf>,
        /// The QEMU binary.
        #[arg(long, default_value = "qemu-system-arm")]
        qemu: String,
        /// Override the scenario's noise seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Grasp scenarios: override the noise (counts rms).
        #[arg(long)]
        noise: Option<f64>,
        /// Grasp scenarios: override the re-solved joints (case-1 or case-2).
        #[arg(long)]
        unknown: Option<String>,
        /// Grasp scenarios: write SVG plots (joints, pose against the truth, contact paths) into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Inject the faults of this file (e.g. faults/all.toml) and check every reaction (in process).
        #[arg(long)]
        faults: Option<PathBuf>,
        /// Grasp scenarios: lose each potentiometer frame with this probability (0 to 1) once tracking runs.
        #[arg(long)]
        loss: Option<f64>,
    },
    /// Expose the controller as an SLCAN device on a TCP address.
    Serve {
        /// Address to listen on, e.g. 127.0.0.1:20100 (port 0 picks a free one).
        #[arg(long)]
        slcan: String,
        /// Hand file whose sensors set the calibration (default: nominal).
        #[arg(long)]
        hand: Option<PathBuf>,
        /// Exit when the first client disconnects.
        #[arg(long)]
        once: bool,
        /// Write every frame, both directions, to this candump log.
        #[arg(long)]
        log: Option<PathBuf>,
    },
    /// Joint angles and positions of one finger of a wrap-model hand at radius R.
    Posture {
        /// Wrap-model hand file (e.g. hands/wrap/case-study.toml).
        hand: PathBuf,
        /// The finger's name in the file.
        #[arg(long)]
        finger: String,
        /// Radius of the virtual circle, mm (with --eccentricity: the ellipse's semi-axis along the palm).
        #[arg(long = "r")]
        r_mm: f64,
        /// Wrap an ellipse of this eccentricity instead of a circle (section 2.2).
        #[arg(long)]
        eccentricity: Option<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Draw every finger of the hand around the virtual circle into this SVG.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Every root R of eq. 3, 4 and 5 for a circle configuration file.
    Circles {
        /// Circle configuration file (e.g. examples/circles/trio.toml).
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Draw the configuration and each residual over R into this SVG.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Send radius profiles in profile mode and check every joint command against the wrap model.
    Profile {
        /// Profile scenario file; the built-in profiles/grasp.toml when absent.
        file: Option<PathBuf>,
        /// Where the controller runs.
        #[arg(long, value_enum, default_value = "inproc")]
        target: TargetKind,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Firmware ELF for --target qemu (default: build firmware/ in release and use it).
        #[arg(long)]
        elf: Option<PathBuf>,
    },
    /// Plan a power grasp (seed 001): the posture by Nelder-Mead, spiral fingertip paths, joint angles.
    Plan {
        /// Plan file (e.g. plans/parallel.toml).
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Write the whole trajectory (joint angles per sample) to this CSV file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Print only the objective at X_MM,ALPHA_DEG (JSON), for outside optimisers.
        #[arg(long, value_name = "X_MM,ALPHA_DEG", allow_hyphen_values = true)]
        eval: Option<String>,
        /// Draw the hand, the object and the spirals into this SVG (and the joint angles beside it).
        #[arg(long)]
        plot: Option<PathBuf>,
        /// With --target: write every frame, both directions, to this candump log.
        #[arg(long)]
        log: Option<PathBuf>,
        /// Send the plan as a PlanRequest to a controller and check what it streams.
        #[arg(long, value_enum)]
        target: Option<TargetKind>,
        /// Firmware ELF for --target qemu (default: build firmware/ in release and use it).
        #[arg(long)]
        elf: Option<PathBuf>,
    },
    /// Recognise a grasp from its contact web (seed 004): virtual fingers, C_eff, class.
    Recognize {
        /// Contacts file (e.g. examples/grasps/example-1.toml).
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Draw the contact web and the virtual fingers into this SVG.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Print docs/validation.md: the seeds' tables and scenarios recomputed beside the paper's values.
    Validation {
        /// Also write the figures (tracking-noise.svg) into this directory.
        #[arg(long)]
        figures: Option<PathBuf>,
    },
    /// Measure the release firmware in QEMU: instructions per stage and per 50 Hz step of
    /// every scenario, the probes, the flash, static RAM and stack, checked against the budgets.
    Bench {
        /// What to measure (the firmware on the target).
        #[arg(value_enum)]
        what: BenchWhat,
        /// Firmware ELF (default: build firmware/ in release and use it).
        #[arg(long)]
        elf: Option<PathBuf>,
        /// The QEMU binary.
        #[arg(long, default_value = "qemu-system-arm")]
        qemu: String,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Print the report as the Markdown of docs/performance.md.
        #[arg(long)]
        markdown: bool,
        /// Only the scenarios whose name contains this (e.g. `plans`), and the probes.
        #[arg(long)]
        only: Option<String>,
    },
    /// Feed a candump log to an in-process controller.
    Replay {
        /// The candump log (`(time) iface ID#DATA` lines).
        file: PathBuf,
        /// Hand file whose sensors set the calibration (default: nominal).
        #[arg(long)]
        hand: Option<PathBuf>,
        /// Write the controller's frames to this candump log.
        #[arg(long)]
        log: Option<PathBuf>,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// What `handctl bench` measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum BenchWhat {
    /// The firmware ELF in QEMU mps2-an386 with -icount shift=0.
    Target,
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(error) => {
            eprintln!("handctl: {error:#}");
            ExitCode::from(2)
        }
    }
}

fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("installing the Ctrl-C handler")?;
    Ok(stop)
}

fn calibration_of(hand: Option<&PathBuf>) -> Result<Calibration> {
    Ok(match hand {
        Some(path) => Hand::load(path)?.calibration(),
        None => Calibration::NOMINAL,
    })
}

fn open_log(path: Option<&PathBuf>) -> Result<Option<FrameLog>> {
    path.map(|p| FrameLog::create(p, "can0").with_context(|| format!("creating {}", p.display())))
        .transpose()
}

/// The controller under test: in process with `calibration`, or the
/// firmware in QEMU (built unless `elf` is given).
fn make_target(
    kind: TargetKind,
    elf: Option<PathBuf>,
    program: String,
    quiet: bool,
    calibration: Calibration,
    realtime: bool,
) -> Result<Box<dyn Target>> {
    Ok(match kind {
        TargetKind::Inproc => Box::new(InProcess::new(ControllerConfig {
            calibration,
            ..ControllerConfig::default()
        })),
        TargetKind::Qemu => {
            let elf = match elf {
                Some(elf) => elf,
                None => {
                    if !quiet {
                        eprintln!("handctl: building the firmware (release)...");
                    }
                    qemu::build_firmware()?
                }
            };
            // A lockstep run counts instructions as time: the firmware's
            // clock then does not depend on how fast this host emulates.
            let options = QemuOptions {
                program,
                realtime,
                icount_shift: if realtime { None } else { Some(0) },
                ..QemuOptions::default()
            };
            Box::new(
                Qemu::launch(&elf, &options)
                    .with_context(|| format!("starting {}", elf.display()))?,
            )
        }
    })
}

/// Prints a checking run's report (JSON or summary); fails the process when
/// a check failed.
fn finish<R: serde::Serialize>(
    report: &R,
    json: bool,
    summary: &str,
    passed: bool,
) -> Result<ExitCode> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        print!("{summary}");
    }
    Ok(if passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Sim {
            scenario,
            target,
            json,
            log,
            elf,
            qemu: program,
            seed,
            noise,
            unknown,
            plot: plot_dir,
            faults,
            loss,
        } => {
            if let Some(path) = scenario
                .as_ref()
                .filter(|p| GraspScenario::is_grasp_file(p))
            {
                let mut scenario = GraspScenario::load(path)?;
                if let Some(seed) = seed {
                    scenario.seed = seed;
                }
                if let Some(noise) = noise {
                    scenario.noise_counts_rms = noise;
                }
                if let Some(unknown) = unknown {
                    scenario.set_unknown(&unknown).map_err(anyhow::Error::msg)?;
                }
                if let Some(loss) = loss {
                    if !(0.0..=1.0).contains(&loss) {
                        bail!("--loss {loss}: a probability, 0 to 1");
                    }
                    scenario.frame_loss = loss;
                }
                let mut log = open_log(log.as_ref())?;
                let mut target =
                    make_target(target, elf, program, json, Calibration::NOMINAL, false)?;
                let report = grasp::run::run_scenario(&scenario, target.as_mut(), log.as_mut());
                drop(target);
                let report = report?;
                if let Some(dir) = plot_dir {
                    for file in grasp::plots::write_all(&report, &dir)? {
                        eprintln!("handctl: wrote {}", file.display());
                    }
                }
                return finish(&report, json, &report.summary(), report.passed);
            }
            if let Some(faults) = faults {
                if scenario
                    .as_ref()
                    .is_some_and(|p| GraspScenario::is_grasp_file(p))
                {
                    bail!("--faults applies to the joint scenarios, not to grasp scenarios");
                }
                if target != TargetKind::Inproc {
                    bail!(
                        "--faults runs in process: each answer is matched to the step that caused it"
                    );
                }
                let mut scenario = match scenario {
                    Some(path) => Scenario::load(&path)?,
                    None => Scenario::builtin()?,
                };
                if let Some(seed) = seed {
                    scenario.seed = seed;
                }
                let plan = handctl_host_sim::faults::FaultPlan::load(&faults)?;
                let mut log = open_log(log.as_ref())?;
                let mut target = make_target(
                    target,
                    elf,
                    program,
                    json,
                    scenario.hand.calibration(),
                    false,
                )?;
                let report =
                    handctl_host_sim::faults::run(&scenario, &plan, target.as_mut(), log.as_mut())?;
                return finish(&report, json, &report.summary(), report.passed);
            }
            if noise.is_some() || unknown.is_some() || plot_dir.is_some() || loss.is_some() {
                bail!(
                    "--noise, --unknown, --plot and --loss apply to grasp scenarios (files with an [object] table)"
                );
            }
            let mut scenario = match scenario {
                Some(path) => Scenario::load(&path)?,
                None => Scenario::builtin()?,
            };
            if let Some(seed) = seed {
                scenario.seed = seed;
            }
            let stop = interrupt_flag()?;
            let mut log = open_log(log.as_ref())?;
            let calibration = scenario.hand.calibration();
            if target == TargetKind::Qemu && calibration != Calibration::NOMINAL {
                eprintln!(
                    "handctl: warning: the firmware runs the nominal calibration; {}'s sensors differ",
                    scenario.hand.name
                );
            }
            let mut target = make_target(target, elf, program, json, calibration, true)?;
            let bar = if json || target.name() == "inproc" {
                indicatif::ProgressBar::hidden()
            } else {
                indicatif::ProgressBar::new(scenario.samples() as u64)
            };
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} {msg} [{bar:30}] {pos}/{len} samples",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar.set_message(format!("{} on {}", scenario.name, target.name()));
            let mut progress = |done: usize, _total: usize| {
                bar.set_position(done as u64);
                !stop.load(Ordering::Relaxed)
            };
            let report = sim::run(&scenario, target.as_mut(), log.as_mut(), &mut progress);
            bar.finish_and_clear();
            drop(target);
            let report = report?;
            finish(&report, json, &report.summary(), report.passed)
        }
        Command::Serve {
            slcan,
            hand,
            once,
            log,
        } => {
            let calibration = calibration_of(hand.as_ref())?;
            let listener =
                TcpListener::bind(&slcan).with_context(|| format!("listening on {slcan}"))?;
            let address = listener.local_addr()?;
            if !address.ip().is_loopback() {
                bail!(
                    "{address} is not a loopback address: handctl serves on 127.0.0.0/8 or [::1] only"
                );
            }
            println!("handctl: SLCAN device on {address}");
            let stop = interrupt_flag()?;
            let mut log = open_log(log.as_ref())?;
            let options = ServeOptions {
                config: ControllerConfig {
                    calibration,
                    ..ControllerConfig::default()
                },
                once,
            };
            let counters = serve_controller(&listener, &options, &stop, log.as_mut())?;
            eprintln!(
                "handctl: served {} client(s), {} frames in, {} frames out",
                counters.sessions, counters.frames_in, counters.frames_out
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Posture {
            hand,
            finger,
            r_mm,
            eccentricity,
            json,
            plot,
        } => {
            let wrap = WrapHand::load(&hand)?;
            let Some(model) = wrap.finger(&finger) else {
                bail!(
                    "{}: no finger {finger:?}; the hand has {:?}",
                    hand.display(),
                    wrap.finger_names()
                );
            };
            let report = match eccentricity {
                None => model.report(&wrap.name, r_mm).map_err(anyhow::Error::from),
                Some(e) => model
                    .report_elliptic(&wrap.name, r_mm, e)
                    .map_err(anyhow::Error::from),
            }
            .with_context(|| format!("{}: finger {finger}", hand.display()))?;
            if let Some(path) = plot {
                std::fs::write(&path, plot::posture_svg(&wrap, r_mm))
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!(
                    "{} / {} at R = {} mm (valid R: {:.3} .. {:.3} mm)",
                    report.hand, report.finger, r_mm, report.valid_r_mm[0], report.valid_r_mm[1]
                );
                let [a, b, c] = report.angles_deg;
                println!("angles (deg)   {a:.3} {b:.3} {c:.3}");
                for (name, p) in ["MCP", "PIP", "DIP", "tip"].iter().zip(report.joints_mm) {
                    println!("{name:<4} (mm)     {:9.3} {:9.3}", p[0], p[1]);
                }
                println!(
                    "centre (mm)    {:9.3} {:9.3}",
                    report.centre_mm[0], report.centre_mm[1]
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Circles { file, json, plot } => {
            let problem = CircleProblem::load(&file)?;
            let report = problem
                .solve(&RootOptions::default())
                .map_err(|e| anyhow::anyhow!("{}: root search failed: {e:?}", file.display()))?;
            if let Some(path) = plot {
                std::fs::write(&path, plot::circles_svg(&problem, &report))
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                let show = |v: &[f64]| {
                    v.iter()
                        .map(|r| format!("{r:.2}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                println!(
                    "{} over R in [{}, {}] mm",
                    report.configuration, report.r_range_mm[0], report.r_range_mm[1]
                );
                println!("eq. 3  {}", show(&report.eq3));
                println!("eq. 4  {}", show(&report.eq4));
                println!("eq. 5  {}", show(&report.eq5));
                println!(
                    "poles  {} (configuration matrix singular)",
                    show(&report.poles)
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Profile {
            file,
            target,
            json,
            elf,
        } => {
            let scenario = match file {
                Some(path) => ProfileScenario::load(&path)?,
                None => ProfileScenario::builtin()?,
            };
            let mut target = make_target(
                target,
                elf,
                "qemu-system-arm".into(),
                json,
                Calibration::NOMINAL,
                true,
            )?;
            let report = profile_run::run(&scenario, target.as_mut());
            drop(target);
            let report = report?;
            finish(&report, json, &report.summary(), report.passed)
        }
        Command::Plan {
            file,
            json,
            csv,
            eval,
            plot: plot_file,
            target,
            elf,
            log,
        } => {
            let plan_file = handctl_host_sim::plan::PlanFile::load(&file)?;
            if let Some(kind) = target {
                let mut target = make_target(
                    kind,
                    elf,
                    "qemu-system-arm".into(),
                    json,
                    Calibration::NOMINAL,
                    true,
                )?;
                let mut log = open_log(log.as_ref())?;
                let report =
                    handctl_host_sim::plan_run::run(&plan_file, target.as_mut(), log.as_mut());
                drop(target);
                let report = report?;
                return finish(&report, json, &report.summary(), report.passed);
            }
            if let Some(point) = eval {
                let (x, alpha) = point
                    .split_once(',')
                    .and_then(|(x, a)| {
                        Some((x.trim().parse::<f64>().ok()?, a.trim().parse::<f64>().ok()?))
                    })
                    .ok_or_else(|| anyhow::anyhow!("--eval wants X_MM,ALPHA_DEG, e.g. 20,0"))?;
                let value = plan_file.objective(x, alpha);
                println!(
                    "{}",
                    serde_json::json!({"x_mm": x, "alpha_deg": alpha, "objective_mm": if value.is_finite() { Some(value) } else { None }})
                );
                return Ok(ExitCode::SUCCESS);
            }
            let plan = plan_file
                .plan()
                .map_err(|e| anyhow::anyhow!("{}: no plan: {e:?}", file.display()))?;
            let report = handctl_host_sim::plan::report(&plan_file, &plan)
                .map_err(|e| anyhow::anyhow!("{}: trajectory: {e:?}", file.display()))?;
            let samples = handctl_host_sim::plan::trajectory(&plan_file, &plan)
                .map_err(|e| anyhow::anyhow!("{}: trajectory: {e:?}", file.display()))?;
            if let Some(path) = csv {
                std::fs::write(&path, handctl_host_sim::plan::csv(&samples))
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            if let Some(path) = plot_file {
                std::fs::write(&path, handctl_host_sim::plan::svg(&plan_file, &plan))
                    .with_context(|| format!("writing {}", path.display()))?;
                let angles = path.with_extension("angles.svg");
                std::fs::write(&angles, handctl_host_sim::plan::angles_svg(&samples))
                    .with_context(|| format!("writing {}", angles.display()))?;
                eprintln!("handctl: wrote {} and {}", path.display(), angles.display());
            }
            finish(&report, json, &report.summary(), true)
        }
        Command::Recognize { file, json, plot } => {
            let report = handctl_host_sim::recognize::recognize(&file)?;
            if let Some(path) = plot {
                std::fs::write(&path, handctl_host_sim::recognize::svg(&file)?)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            finish(&report, json, &report.summary(), true)
        }
        Command::Bench {
            what: BenchWhat::Target,
            elf,
            qemu: program,
            json,
            markdown,
            only,
        } => {
            let elf = match elf {
                Some(elf) => elf,
                None => {
                    eprintln!("handctl: building the firmware (release)...");
                    qemu::build_firmware()?
                }
            };
            let root = qemu::repository_root();
            let report = handctl_host_sim::bench::run(
                &root,
                &elf,
                &program,
                only.as_deref(),
                &mut |what| {
                    eprintln!("handctl: bench: {what}");
                },
            )?;
            if markdown {
                print!("{}", report.markdown());
                return Ok(if report.passed {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::FAILURE
                });
            }
            finish(&report, json, &report.summary(), report.passed)
        }
        Command::Validation { figures } => {
            let root = qemu::repository_root();
            print!("{}", validation::markdown(&root)?);
            let figure = figures.map(|dir| dir.join("tracking-noise.svg"));
            print!("{}", grasp::validation::markdown(&root, figure.as_deref())?);
            let hand = WrapHand::load(&root.join("hands/wrap/case-study.toml"))?;
            print!("{}", handctl_host_sim::recognition_synth::markdown(&hand));
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay {
            file,
            hand,
            log,
            json,
        } => {
            let calibration = calibration_of(hand.as_ref())?;
            let entries = candump::read_log(&file)?;
            let mut log = open_log(log.as_ref())?;
            let report = replay::replay(
                &entries,
                ControllerConfig {
                    calibration,
                    ..ControllerConfig::default()
                },
                log.as_mut(),
            );
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!(
                    "replayed {} entries ({} fed, {} skipped) over {:.2} s\n\
                     samples accepted {}, frames rejected {}\n\
                     produced {} joint frames, {} heartbeats, faults {:?}",
                    report.entries,
                    report.frames_fed,
                    report.frames_skipped,
                    report.duration_s,
                    report.samples_accepted,
                    report.frames_rejected,
                    report.joint_frames,
                    report.heartbeats,
                    report.faults
                );
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
