//! Fault injection (`handctl sim SCENARIO --faults FAULTS.toml`): the
//! shipped plan's every reaction as expected, the checker catching a
//! controller that misbehaves, and fault files' errors naming the field.

use handctl_core::CanFrame;
use handctl_core::controller::ControllerConfig;
use handctl_core::wire::Message;
use handctl_host_sim::files::faults::FaultPlan;
use handctl_host_sim::files::scenario::Scenario;
use handctl_host_sim::runs::faults::{self, FaultReport};
use handctl_host_sim::target::Target;
use handctl_host_sim::target::inproc::InProcess;
use handctl_host_sim::transport::TransportError;
use handctl_tests::repository_root;
use std::path::Path;
use std::time::Duration;

fn scenario() -> Scenario {
    Scenario::load(&repository_root().join("scenarios/faults.toml")).unwrap()
}

fn run(target: &mut dyn Target, plan: &FaultPlan) -> FaultReport {
    faults::run(&scenario(), plan, target, None).unwrap()
}

fn inproc(scenario: &Scenario) -> InProcess {
    InProcess::new(ControllerConfig {
        calibration: scenario.hand.calibration(),
        ..ControllerConfig::default()
    })
}

#[test]
fn every_fault_of_the_shipped_plan_gets_its_reaction() {
    let plan = FaultPlan::load(&repository_root().join("faults/all.toml")).unwrap();
    let report = run(&mut inproc(&scenario()), &plan);
    println!("{}", report.summary());
    assert!(report.passed, "{}", report.summary());
    assert_eq!(report.reactions.len(), plan.faults.len());
    assert!(report.reactions.iter().all(|r| r.ok));
    assert!(report.fresh_commands > 1000 && report.held_commands > 100);
}

/// The controller wrapped so that its held commands move by a tenth of a
/// degree, as a controller that extrapolated would: the checker must see it.
struct Extrapolating(InProcess);

impl Target for Extrapolating {
    fn name(&self) -> &'static str {
        "inproc"
    }
    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        self.0.send(frame)
    }
    fn advance(&mut self, at: Duration) -> Result<(), TransportError> {
        self.0.advance(at)
    }
    fn receive(&mut self, wait: Duration) -> Result<Option<CanFrame>, TransportError> {
        let Some(frame) = self.0.receive(wait)? else {
            return Ok(None);
        };
        match Message::parse(&frame, handctl_core::wire::NodeId::DEFAULT) {
            Ok((Message::JointCommand(command), counter)) if command.held() => {
                let mut angles = command.decidegrees();
                angles[1] += 1;
                let moved =
                    handctl_core::wire::JointCommand::new(command.finger(), true, angles).unwrap();
                Ok(Some(
                    Message::JointCommand(moved).emit(handctl_core::wire::NodeId::DEFAULT, counter),
                ))
            }
            _ => Ok(Some(frame)),
        }
    }
    fn response_timeout(&self) -> Duration {
        Duration::ZERO
    }
}

#[test]
fn a_held_posture_that_moves_is_caught() {
    let plan = FaultPlan::parse(
        Path::new("burst.toml"),
        "[[fault]]\nkind = \"burst-loss\"\nfrom_s = 1.0\nto_s = 1.3\n",
    )
    .unwrap();
    let honest = run(&mut inproc(&scenario()), &plan);
    assert!(honest.passed, "{}", honest.summary());
    let report = run(&mut Extrapolating(inproc(&scenario())), &plan);
    assert!(!report.passed);
    assert!(
        report.failures.iter().any(|f| f.contains("held at")),
        "{}",
        report.summary()
    );
}

#[test]
fn a_fault_whose_reaction_cannot_come_fails() {
    // Channel 6 stuck for 1.2 s: 60 samples, detected after 50. Cut to 1.1 s
    // the stuck detection must still come; the plan passes. A controller
    // whose stuck detection waited longer would fail it: the reaction is
    // required, not merely allowed.
    let plan = FaultPlan::parse(
        Path::new("stuck.toml"),
        "[[fault]]\nkind = \"stuck\"\nchannel = 6\nfrom_s = 1.0\nto_s = 2.2\n",
    )
    .unwrap();
    let report = run(&mut inproc(&scenario()), &plan);
    assert!(report.passed, "{}", report.summary());
    let mut config = ControllerConfig::default();
    config.limits.stuck_samples = 200;
    config.calibration = scenario().hand.calibration();
    let report = run(&mut InProcess::new(config), &plan);
    assert!(!report.passed);
    assert!(!report.reactions[0].ok, "{}", report.summary());
}

/// A corrupted frame that is also held back (overtaken or delayed) is still
/// corrupted when it arrives: its sample is not an intact one the
/// controller must answer.
#[test]
fn a_corrupted_frame_held_back_is_still_corrupted() {
    let plan = FaultPlan::parse(
        Path::new("corrupt-reorder.toml"),
        "seed = 3\n\
         [[fault]]\nkind = \"corrupt\"\nprobability = 1.0\nbits = 2\nfrom_s = 1.0\nto_s = 2.0\n\
         [[fault]]\nkind = \"reorder\"\nprobability = 0.5\nfrom_s = 1.0\nto_s = 2.0\n\
         [[fault]]\nkind = \"delay\"\nperiods = 1\nfrom_s = 1.5\nto_s = 2.0\n",
    )
    .unwrap();
    let report = run(&mut inproc(&scenario()), &plan);
    // Every frame of the second second is corrupted: none of its 50 samples
    // is intact, whichever frames were held back (the reordering's own
    // reaction, a sequence error, cannot come through the CRC errors).
    for reaction in &report.reactions[1..] {
        assert!(
            reaction.observed.contains("0 of 0 intact samples answered"),
            "{}",
            report.summary()
        );
    }
    let samples = scenario().samples();
    assert!(
        report.verified_samples <= samples - 50,
        "{} of {samples}",
        report.verified_samples
    );
}

/// A babbling sender on a command identifier: some of its random frames
/// pass every E2E check (docs/reliability.md gives the rate) and are valid
/// commands, which the controller refuses in exoskeleton mode
/// (command-rejected); the checker expects that reaction.
#[test]
fn a_babbling_sender_on_a_command_identifier_is_judged_by_its_reaction() {
    let plan = FaultPlan::parse(
        Path::new("babble-plan-request.toml"),
        "seed = 11\n\
         [[fault]]\nkind = \"babble\"\nid = 0x121\nper_period = 200\nfrom_s = 1.0\nto_s = 3.0\n",
    )
    .unwrap();
    let report = run(&mut inproc(&scenario()), &plan);
    assert!(report.passed, "{}", report.summary());
    assert!(
        report.reactions[0].observed.contains("command-rejected"),
        "{}",
        report.summary()
    );
}

#[test]
fn bad_fault_files_name_the_field() {
    let cases = [
        (
            "[[fault]]\nkind = \"loss\"\nprobability = -0.5\nfrom_s = 0.0\nto_s = 1.0\n",
            "fault[0].probability",
        ),
        (
            "[[fault]]\nkind = \"loss\"\nprobability = 0.5\nfrom_s = 2.0\nto_s = 1.0\n",
            "fault[0].to_s",
        ),
        (
            "[[fault]]\nkind = \"stuck\"\nchannel = 16\nfrom_s = 0.0\nto_s = 1.0\n",
            "fault[0].channel",
        ),
        (
            "[[fault]]\nkind = \"corrupt\"\nprobability = nan\nbits = 1\nfrom_s = 0.0\nto_s = 1.0\n",
            "fault[0].probability",
        ),
        (
            "[[fault]]\nkind = \"loss\"\nprobabilty = 0.5\nfrom_s = 0.0\nto_s = 1.0\n",
            "probabilty",
        ),
        (
            "[[fault]]\nkind = \"meteor\"\nfrom_s = 0.0\nto_s = 1.0\n",
            "meteor",
        ),
        ("seed = 1\n", "fault"),
        (
            "[[fault]]\nkind = \"bus-off\"\nfrom_s = 0.0\nto_s = 1.0\nprobability = 0.5\n",
            "probability",
        ),
        (
            "[[fault]]\nkind = \"burst-loss\"\nfrom_s = 0.0\nto_s = 1.0\nperiods = 2\n",
            "periods",
        ),
        (
            "[[fault]]\nkind = \"babble\"\nid = 0x029\nper_period = 1000\nfrom_s = 0.0\nto_s = 3600.0\n",
            "fault[0].per_period: 1000 frames a period for 3600 s is more babble",
        ),
    ];
    for (text, field) in cases {
        let error = FaultPlan::parse(Path::new("bad.toml"), text).unwrap_err();
        let message = error.to_string();
        assert!(
            message.contains(field) && message.contains("bad.toml"),
            "{text}: {message}"
        );
    }
}
