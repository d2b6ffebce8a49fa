//! The controller: one state machine shared by the firmware and the
//! simulator.
//!
//! ```text
//! step(now, incoming frames, outbox)
//! ```
//!
//! All state lives in [`Controller`], which the caller owns; time is passed
//! in; outgoing frames go into a caller-owned [`Outbox`]. The same input
//! sequence with the same instants gives the same output frames, bit for
//! bit, on every machine.
//!
//! ## Behaviour
//!
//! * **Input**: [`PotSamples`] frames are decoded with CRC and counter
//!   supervision, joined into complete 16-channel samples
//!   ([`SampleAssembler`]) and calibrated in fixed point into the measured
//!   [`Posture`].
//! * **Output in [`Mode::Exoskeleton`]**: for every complete sample, four
//!   [`JointCommand`] frames (thumb first) with the measured posture.
//!   [`Mode::Idle`] commands nothing.
//! * **Stale input**: once a sample has been accepted, if no complete sample
//!   follows within [`ControllerConfig::input_timeout`], the controller sets
//!   [`FaultFlags::INPUT_STALE`], sends an [`FaultCode::InputTimeout`] fault
//!   and re-sends the *last measured* posture, flagged `held`, every
//!   [`ControllerConfig::hold_period`]: it never extrapolates. The next
//!   complete sample clears the condition and sends [`FaultCode::ErrorReset`].
//! * **Bad frames** (length, CRC, reserved bits, range, counter) are dropped
//!   and counted; the first of each [`FaultCode`] between two heartbeats
//!   sends a [`Fault`] frame naming the code and the offending identifier.
//!   Frames that are not ours (unknown or extended identifiers, remote
//!   frames) are ignored, as any CAN node ignores foreign traffic.
//! * **Heartbeat**: a [`Status`] frame every
//!   [`ControllerConfig::heartbeat_period`], starting at the first step.
//!
//! ## Cost
//!
//! Per incoming frame: one decode (a CRC over 9 bytes, bounds-checked field
//! extraction); per complete sample: 16 fixed-point multiplications and four
//! encodes. No loop depends on anything but the number of incoming frames.

mod assembler;
pub mod grasp;
mod outbox;
mod probe;
pub mod recovery;

pub use assembler::SampleAssembler;
pub use grasp::{GraspConfig, GraspEvent, GraspSession};
pub use outbox::{CapacityError, Outbox};

use crate::CanFrame;
use crate::acquisition::{
    CalibrationFailure, CalibrationRecord, CaptureDone, ChannelFault, Jig, PlausibilityLimits,
    PlausibilityMonitor, TwoPoseCalibrator,
};
use crate::calibration::Calibration;
use crate::cost::{CycleCounter, Meter, Stage};
use crate::e2e::{CheckStatus, Supervision, SupervisionConfig, SupervisionState};
use crate::joint_model::{RProfile, WrapHandModel};
use crate::posture::JointAngle;
use crate::posture::Posture;
use crate::real::Real;
use crate::time::{Duration, Instant};
use crate::wire::{
    CHANNELS, CalibrationAction, CalibrationCommand, CalibrationResult, Decoder, Encoder, Error,
    FINGERS, Fault, FaultCode, FaultFlags, GraspCommand, GraspOutcome, JOINTS_PER_FINGER,
    JointCommand, Message, MessageKind, Mode, PROFILE_DURATION_UNIT_MS, PlanOutcome, PlanRequest,
    PlanResult, PotSamples, ProfileCommand, Status,
};
use crate::wire::{CostAction, CostRequest, Footprint, StageCostReport, StageTotalReport};
use grasp::PoseFrames;
use recovery::{PostureReturn, ReturnLimits};

/// An outbox capacity that no step of the current modes can exceed.
pub const RECOMMENDED_OUTBOX: usize = 40;

/// Settings fixed at start-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Per-channel gain, offset and sign.
    pub calibration: Calibration,
    /// Longest gap between complete samples before the input is stale.
    pub input_timeout: Duration,
    /// How often the held posture is re-sent while the input is stale.
    pub hold_period: Duration,
    /// Interval between [`Status`] frames.
    pub heartbeat_period: Duration,
    /// Counter steps accepted between two frames of a stream (1 = no loss).
    pub max_counter_delta: u8,
    /// The mode after reset.
    pub initial_mode: Mode,
    /// The wrap-model hand of [`Mode::Profile`]; `None` refuses profiles.
    pub hand: Option<WrapHandModel<f32>>,
    /// The calibration jig's second pose.
    pub jig: Jig,
    /// Limits of the per-channel plausibility checks.
    pub limits: PlausibilityLimits,
    /// The grasp tracker of [`Mode::Exoskeleton`]; `None` refuses grasps.
    pub grasp: Option<GraspConfig>,
    /// The power-grasp planner of [`Mode::Profile`]; `None` refuses plans.
    pub planner: Option<PlannerConfig>,
    /// The E2E state machine of the potentiometer stream (its window is
    /// [`SUPERVISION_WINDOW`] frames).
    pub supervision: SupervisionConfig,
    /// The way back from a hold (`recovery`): velocity, acceleration and
    /// jerk of the commanded posture until it meets the measured one.
    pub return_limits: ReturnLimits,
    /// The exoskeleton's sample period, which the return's limits are
    /// counted in.
    pub sample_period: Duration,
}

/// What the transport under the controller reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportEvent {
    /// Bus-off: the CAN controller has left the bus.
    BusOff,
    /// Back on the bus.
    Recovered,
}

/// Frames in the potentiometer stream's supervision window (four samples).
pub const SUPERVISION_WINDOW: usize = 16;

/// The power-grasp planner's settings (seed 001).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerConfig {
    /// The hand.
    pub hand: crate::planner::PlannerHand<f32>,
    /// The posture search.
    pub search: crate::solver::NelderMeadOptions,
    /// Fingers wrapped per profile tick while planning: the slice of work
    /// that keeps a control period within its budget (one finger's share
    /// of eq. (1) costs about 20 000 instructions on the M4F,
    /// docs/performance.md).
    pub fingers_per_step: u8,
}

impl PlannerConfig {
    /// Table I's hand, `fminsearch`'s method with tolerances of 0.001 mm
    /// and 0.001 degree (a tenth of the `PlanResult`'s resolution; `f32`
    /// resolves eq. (1) near 756 mm to 6e-5 mm, so `fminsearch`'s 1e-4 would
    /// spend its last iterations on rounding), two fingers per tick.
    pub fn table_i() -> Self {
        PlannerConfig {
            hand: crate::planner::PlannerHand::table_i(),
            search: crate::solver::NelderMeadOptions {
                x_tolerance: 1e-3,
                f_tolerance: 1e-3,
                ..crate::solver::NelderMeadOptions::fminsearch(2)
            },
            fingers_per_step: 2,
        }
    }
}

/// A plan being streamed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ActivePlan {
    plan: crate::planner::GraspPlan<f32>,
    /// Profile ticks streamed so far: the stream's clock counts periods,
    /// so the same request gives the same frames whatever the jitter of
    /// the loop.
    sample: u32,
}

/// A plan being computed, a slice per profile tick.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Planning {
    job: crate::planner::PlanJob<f32>,
    ticks: u32,
}

/// The supervision check of a potentiometer frame that failed to decode;
/// `None` for any other stream's frame.
fn pot_check(error: &Error) -> Option<CheckStatus> {
    let pot = (0..4u8).any(|g| MessageKind::PotSamples(g).can_id() == error.id());
    if !pot {
        return None;
    }
    Some(match error {
        Error::CounterRepeated { .. } => CheckStatus::Repeated,
        Error::CounterJump { .. } => CheckStatus::WrongSequence,
        Error::WrongLength { .. }
        | Error::BadCrc { .. }
        | Error::ReservedBits { .. }
        | Error::OutOfRange { .. } => CheckStatus::Error,
        Error::ExtendedId { .. } | Error::RemoteFrame { .. } | Error::UnknownId { .. } => {
            return None;
        }
    })
}

fn refused_plan(outcome: PlanOutcome) -> PlanResult {
    PlanResult {
        outcome,
        x_centimm: 0,
        alpha_centideg: 0,
        evaluations: 0,
    }
}

impl Default for ControllerConfig {
    /// 50 Hz input: 60 ms (three periods) timeout, 20 ms hold and profile
    /// period, 10 Hz heartbeat, two lost frames tolerated, nominal
    /// calibration, the case-study hand of seed 000 for profiles.
    fn default() -> Self {
        ControllerConfig {
            calibration: Calibration::NOMINAL,
            input_timeout: Duration::from_millis(60),
            hold_period: Duration::from_millis(20),
            heartbeat_period: Duration::from_millis(100),
            max_counter_delta: 3,
            initial_mode: Mode::Exoskeleton,
            hand: WrapHandModel::case_study().ok(),
            jig: Jig::DEFAULT,
            limits: PlausibilityLimits::DEFAULT,
            grasp: Some(GraspConfig::average_adult()),
            planner: Some(PlannerConfig::table_i()),
            supervision: SupervisionConfig::POT_STREAM,
            return_limits: ReturnLimits::DEFAULT,
            sample_period: Duration::from_millis(20),
        }
    }
}

/// A profile running on one finger.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ActiveProfile {
    profile: RProfile<f32>,
    started: Instant,
}

/// Counters since start, for diagnostics (the wire carries 16-bit copies).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Statistics {
    /// Frames handed to the controller.
    pub frames_received: u32,
    /// Frames dropped by the decoder for a protocol error.
    pub frames_rejected: u32,
    /// Frames that were not handctl traffic.
    pub frames_ignored: u32,
    /// Complete samples accepted.
    pub samples_accepted: u32,
    /// Frames produced.
    pub frames_sent: u32,
    /// Frames refused by a full outbox.
    pub frames_dropped: u32,
    /// Potentiometer frames not used because their stream's E2E
    /// supervision was not valid.
    pub frames_untrusted: u32,
}

/// The controller state machine. See the [module documentation](self).
#[derive(Clone, Debug)]
pub struct Controller {
    config: ControllerConfig,
    mode: Mode,
    decoder: Decoder,
    encoder: Encoder,
    assembler: SampleAssembler,
    measured: Option<Posture>,
    last_sample_at: Option<Instant>,
    stale: bool,
    next_hold_at: Instant,
    next_heartbeat_at: Option<Instant>,
    reported: FaultFlags,
    reported_codes: u16,
    statistics: Statistics,
    profiles: [Option<ActiveProfile>; FINGERS],
    next_profile_at: Instant,
    calibrator: TwoPoseCalibrator,
    plausibility: PlausibilityMonitor,
    channel_faults: [Option<ChannelFault>; CHANNELS],
    last_good: [Option<JointAngle>; CHANNELS],
    pending_save: Option<CalibrationRecord>,
    grasp: Option<GraspSession>,
    tracking_failures_reported: bool,
    pot_supervision: Supervision<SUPERVISION_WINDOW>,
    input_invalid: bool,
    returning: Option<PostureReturn>,
    /// The transport is bus-off: nothing is sent until it recovers.
    bus_off: bool,
    /// The last commanded posture while it is not the measured one (on the
    /// way back from a hold): what a new hold repeats.
    last_commanded: Option<Posture>,
    plan: Option<ActivePlan>,
    planning: Option<Planning>,
    meter: Meter,
    /// Ticks of the controller's calls since the last period ended.
    period_ticks: u32,
    /// The mode whose period the current call ends, if it ends one.
    period_ends: Option<Mode>,
    footprint_requested: bool,
}

impl Controller {
    /// A controller in `config.initial_mode` with no measured posture.
    pub fn new(config: ControllerConfig) -> Self {
        Controller {
            grasp: config.grasp.map(GraspSession::new),
            tracking_failures_reported: false,
            pot_supervision: Supervision::new(config.supervision),
            input_invalid: false,
            returning: None,
            bus_off: false,
            last_commanded: None,
            plan: None,
            planning: None,
            meter: Meter::new(),
            period_ticks: 0,
            period_ends: None,
            footprint_requested: false,
            config,
            mode: config.initial_mode,
            decoder: Decoder::new(config.max_counter_delta),
            encoder: Encoder::new_const(),
            assembler: SampleAssembler::new(),
            measured: None,
            last_sample_at: None,
            stale: false,
            next_hold_at: Instant::ZERO,
            next_heartbeat_at: None,
            reported: FaultFlags::NONE,
            reported_codes: 0,
            profiles: [None; FINGERS],
            next_profile_at: Instant::ZERO,
            calibrator: TwoPoseCalibrator::new(),
            plausibility: PlausibilityMonitor::new(),
            channel_faults: [None; CHANNELS],
            last_good: [None; CHANNELS],
            pending_save: None,
            statistics: Statistics {
                frames_received: 0,
                frames_rejected: 0,
                frames_ignored: 0,
                samples_accepted: 0,
                frames_sent: 0,
                frames_dropped: 0,
                frames_untrusted: 0,
            },
        }
    }

    /// The current mode.
    pub const fn mode(&self) -> Mode {
        self.mode
    }

    /// Starts the way back from the held posture `from` to the measured
    /// `to`. Out of line, as [`Controller::on_the_way_back`]: the return's
    /// state is over a kilobyte, and inlined its temporaries would sit in
    /// the sample's frame under the tracker's.
    #[inline(never)]
    fn start_return(&mut self, from: &Posture, to: &Posture) {
        let limits = self
            .config
            .return_limits
            .per_sample(self.config.sample_period);
        self.returning = Some(PostureReturn::between(
            from.channels(),
            to.channels(),
            limits,
        ));
    }

    /// The posture to command for the measured `posture`, and whether it is
    /// on the limited way back.
    #[inline(never)]
    fn on_the_way_back(&mut self, posture: &Posture) -> (Posture, bool) {
        match self.returning.as_mut() {
            Some(way) => {
                let (angles, arrived) = way.step(&posture.channels());
                if arrived {
                    self.returning = None;
                }
                (Posture::from_channels(angles), !arrived)
            }
            None => (*posture, false),
        }
    }

    /// What the controller last commanded: the measured posture, or on the
    /// way back from a hold the limited one.
    fn commanded_posture(&self) -> Option<Posture> {
        self.last_commanded.or(self.measured)
    }

    /// The last measured posture, if any sample was accepted.
    pub const fn measured_posture(&self) -> Option<&Posture> {
        self.measured.as_ref()
    }

    /// Active faults: the stale and channel conditions plus those seen
    /// since the last heartbeat.
    pub fn faults(&self) -> FaultFlags {
        let mut flags = self.reported;
        if self.stale {
            flags = flags.union(FaultFlags::INPUT_STALE);
        }
        if self.channel_faults.iter().any(Option::is_some) {
            flags = flags.union(FaultFlags::CHANNEL);
        }
        if self.tracking_failures_reported {
            flags = flags.union(FaultFlags::TRACKING_HELD);
        }
        if self.input_invalid {
            flags = flags.union(FaultFlags::INPUT_INVALID);
        }
        flags
    }

    /// The calibration in use.
    pub const fn calibration(&self) -> &Calibration {
        &self.config.calibration
    }

    /// Each channel's plausibility fault in the last sample.
    pub const fn channel_faults(&self) -> &[Option<ChannelFault>; CHANNELS] {
        &self.channel_faults
    }

    /// The record a `Save` command asked to write, once: the caller owns the
    /// store ([`crate::acquisition::CalibrationStore`]) and writes it.
    pub fn take_pending_save(&mut self) -> Option<CalibrationRecord> {
        self.pending_save.take()
    }

    /// Counters since start.
    pub const fn statistics(&self) -> &Statistics {
        &self.statistics
    }

    /// The configuration.
    pub const fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Meters every stage with `counter` from now on ([`crate::cost`]).
    pub fn set_cycle_counter(&mut self, counter: CycleCounter) {
        self.meter.set_counter(counter);
    }

    /// The cost table (empty without a cycle counter).
    pub const fn meter(&self) -> &Meter {
        &self.meter
    }

    /// True once after a [`CostAction::Report`] request: the firmware then
    /// measures its memory and answers with [`Controller::report_footprint`].
    pub fn take_footprint_request(&mut self) -> bool {
        core::mem::take(&mut self.footprint_requested)
    }

    /// Sends the firmware's [`Footprint`].
    pub fn report_footprint<const N: usize>(
        &mut self,
        footprint: Footprint,
        outbox: &mut Outbox<N>,
    ) {
        self.send(&footprint.into(), outbox);
    }

    /// Adds a call's ticks to the current period and closes the period when
    /// the call ended one.
    fn close_call(&mut self, ticks: u32) {
        self.period_ticks = self.period_ticks.saturating_add(ticks);
        if let Some(mode) = self.period_ends.take() {
            let stage = match mode {
                Mode::Idle => Stage::StepIdle,
                Mode::Exoskeleton => Stage::StepExoskeleton,
                Mode::Profile => Stage::StepProfile,
            };
            self.meter.record(stage, self.period_ticks);
            self.period_ticks = 0;
        }
    }

    /// Handles every frame of `incoming` at `now`, then the timers
    /// ([`Controller::poll`]).
    pub fn step<const N: usize>(
        &mut self,
        now: Instant,
        incoming: &[CanFrame],
        outbox: &mut Outbox<N>,
    ) {
        for frame in incoming {
            self.receive(now, frame, outbox);
        }
        self.poll(now, outbox);
    }

    /// Handles one frame received at `now`.
    pub fn receive<const N: usize>(
        &mut self,
        now: Instant,
        frame: &CanFrame,
        outbox: &mut Outbox<N>,
    ) {
        let call = self.meter.start();
        self.handle(now, frame, outbox);
        let ticks = self.meter.elapsed(call);
        self.close_call(ticks);
    }

    fn handle<const N: usize>(&mut self, now: Instant, frame: &CanFrame, outbox: &mut Outbox<N>) {
        self.statistics.frames_received = self.statistics.frames_received.wrapping_add(1);
        let decode = self.meter.start();
        let decoded = self.decoder.decode(frame);
        self.meter.stop(Stage::Decode, decode);
        match decoded {
            Ok(decoded) => match decoded.message {
                Message::PotSamples(samples) => {
                    if self.supervise(now, CheckStatus::Ok, frame, outbox) {
                        self.accept_pot_frame(now, decoded.counter, &samples, outbox)
                    }
                }
                Message::ModeCommand(command) => self.select_mode(now, command.mode, outbox),
                Message::ProfileCommand(command) => self.start_profile(now, &command, outbox),
                Message::CalibrationCommand(command) => self.calibration_step(&command, outbox),
                Message::GraspHeights(heights) => {
                    if let Some(grasp) = self.grasp.as_mut() {
                        grasp.set_heights(&heights);
                    }
                }
                Message::GraspBox(dims) => {
                    if let Some(grasp) = self.grasp.as_mut() {
                        grasp.set_box(&dims);
                    }
                }
                Message::GraspCommand(command) => self.grasp_command(&command, outbox),
                Message::PlanRequest(request) => self.plan_grasp(&request, outbox),
                Message::CostRequest(request) => self.cost_request(&request, outbox),
                // Another node's output: not addressed to this controller.
                Message::JointCommand(_)
                | Message::Status(_)
                | Message::Fault(_)
                | Message::CalibrationResult(_)
                | Message::GraspResult(_)
                | Message::ObjectPosition(_)
                | Message::ObjectOrientation(_)
                | Message::SolvedJoints(_)
                | Message::PlanResult(_)
                | Message::GraspClass(_)
                | Message::StageCostReport(_)
                | Message::StageTotalReport(_)
                | Message::Footprint(_) => {
                    self.statistics.frames_ignored = self.statistics.frames_ignored.wrapping_add(1);
                }
            },
            Err(error) => {
                if let Some(status) = pot_check(&error) {
                    self.supervise(now, status, frame, outbox);
                }
                self.reject(&error, outbox);
            }
        }
    }

    /// Feeds one check of the potentiometer stream to its E2E state
    /// machine; true when the stream is valid (its frame may be used). On
    /// leaving `Valid` an `input-invalid` fault names the frame that tipped
    /// it; while invalid, samples are dropped, so the input goes stale
    /// (three periods) and the last measured posture is held.
    fn supervise<const N: usize>(
        &mut self,
        now: Instant,
        status: CheckStatus,
        frame: &CanFrame,
        outbox: &mut Outbox<N>,
    ) -> bool {
        let valid = self.pot_supervision.check(status) == SupervisionState::Valid;
        if !valid
            && !self.input_invalid
            && self.pot_supervision.state() == SupervisionState::Invalid
        {
            self.input_invalid = true;
            // The heartbeat carries the new condition in this same step.
            self.next_heartbeat_at = Some(now);
            let id = embedded_can::Frame::id(frame);
            let raw = match id {
                embedded_can::Id::Standard(s) => s.as_raw(),
                embedded_can::Id::Extended(_) => 0,
            };
            self.send_fault(FaultCode::InputInvalid, 0, raw, outbox);
        }
        if valid {
            self.input_invalid = false;
        }
        self.statistics.frames_untrusted = self
            .statistics
            .frames_untrusted
            .wrapping_add(u32::from(!valid));
        valid
    }

    /// The transport's state changed at `now` (the firmware's CAN driver,
    /// the simulator's bus). On [`TransportEvent::BusOff`] the frames
    /// queued in `outbox` are dropped (stale by any recovery) and nothing is
    /// queued until [`TransportEvent::Recovered`], which sends one
    /// `bus-off` fault and sets [`FaultFlags::BUS_OFF`] in the next
    /// heartbeat, and sends the heartbeat at once. Input keeps being read:
    /// the held posture and the stale timer go on as they would.
    pub fn transport<const N: usize>(
        &mut self,
        now: Instant,
        event: TransportEvent,
        outbox: &mut Outbox<N>,
    ) {
        match event {
            TransportEvent::BusOff => {
                let dropped = u32::try_from(outbox.as_slice().len()).unwrap_or(u32::MAX);
                self.statistics.frames_dropped =
                    self.statistics.frames_dropped.wrapping_add(dropped);
                outbox.clear();
                self.bus_off = true;
            }
            TransportEvent::Recovered => {
                if core::mem::take(&mut self.bus_off) {
                    self.reported = self.reported.union(FaultFlags::BUS_OFF);
                    self.send_fault(FaultCode::BusOff, 0, 0, outbox);
                    self.next_heartbeat_at = Some(now);
                }
            }
        }
    }

    /// Runs the timers at `now`: input timeout, held posture, heartbeat.
    pub fn poll<const N: usize>(&mut self, now: Instant, outbox: &mut Outbox<N>) {
        let call = self.meter.start();
        self.timers(now, outbox);
        let ticks = self.meter.elapsed(call);
        self.close_call(ticks);
    }

    fn timers<const N: usize>(&mut self, now: Instant, outbox: &mut Outbox<N>) {
        if self.mode == Mode::Profile && now >= self.next_profile_at {
            self.period_ends = Some(Mode::Profile);
            self.plan_slice(outbox);
            self.next_profile_at = self.next_profile_at + self.config.hold_period;
            if self.next_profile_at <= now {
                self.next_profile_at = now + self.config.hold_period;
            }
            self.command_profiles(now, outbox);
        }
        if let Some(last) = self.last_sample_at
            && self.mode == Mode::Exoskeleton
            && !self.stale
            && now - last > self.config.input_timeout
        {
            self.stale = true;
            self.next_hold_at = now;
            self.send_fault(
                FaultCode::InputTimeout,
                0,
                MessageKind::PotSamples(0).can_id(),
                outbox,
            );
        }
        if self.stale && now >= self.next_hold_at {
            self.next_hold_at = now + self.config.hold_period;
            if let Some(posture) = self.commanded_posture() {
                self.command(&posture, true, outbox);
            }
        }
        let due = *self.next_heartbeat_at.get_or_insert(now);
        if now >= due {
            let status = Status {
                mode: self.mode,
                faults: self.faults(),
                samples_accepted: self.statistics.samples_accepted as u16,
                frames_rejected: self.statistics.frames_rejected as u16,
            };
            if self.send(&status.into(), outbox) {
                self.reported = FaultFlags::NONE;
                self.reported_codes = 0;
            }
            let next = due + self.config.heartbeat_period;
            self.next_heartbeat_at = Some(if next > now {
                next
            } else {
                now + self.config.heartbeat_period
            });
        }
    }

    fn cost_request<const N: usize>(&mut self, request: &CostRequest, outbox: &mut Outbox<N>) {
        match request.action {
            CostAction::Report => {
                for stage in Stage::ALL {
                    let cost = self.meter.cost(stage);
                    if cost.calls == 0 {
                        continue;
                    }
                    let calls = u16::try_from(cost.calls).unwrap_or(u16::MAX);
                    self.send(
                        &StageCostReport {
                            stage,
                            calls,
                            max_ticks: cost.max,
                        }
                        .into(),
                        outbox,
                    );
                    self.send(
                        &StageTotalReport {
                            stage,
                            total_ticks: cost.total,
                        }
                        .into(),
                        outbox,
                    );
                }
                self.footprint_requested = true;
            }
            CostAction::Reset => self.meter.reset(),
            CostAction::Probe { stage, repetitions } => {
                crate::controller::probe::run(self, stage, repetitions);
            }
        }
    }

    fn select_mode<const N: usize>(&mut self, now: Instant, mode: Mode, outbox: &mut Outbox<N>) {
        if mode == self.mode {
            return;
        }
        self.mode = mode;
        self.plan = None;
        self.planning = None;
        if let Some(grasp) = self.grasp.as_mut() {
            grasp.stop();
        }
        // Input supervision restarts with the next sample of the new mode.
        self.last_sample_at = None;
        self.returning = None;
        self.last_commanded = None;
        if core::mem::take(&mut self.stale) {
            self.send_fault(FaultCode::ErrorReset, 0, 0, outbox);
        }
        self.next_profile_at = now;
    }

    /// Checks a profile against the hand and starts it at `now`.
    fn start_profile<const N: usize>(
        &mut self,
        now: Instant,
        command: &ProfileCommand,
        outbox: &mut Outbox<N>,
    ) {
        let finger = usize::from(command.finger);
        let r_start = f32::from(command.r_start_decimm) / 10.0;
        let r_end = f32::from(command.r_end_decimm) / 10.0;
        let valid = self
            .config
            .hand
            .as_ref()
            .and_then(|hand| hand.fingers.get(finger))
            .is_some_and(|model| {
                let interval = model.interval();
                interval.contains(r_start)
                    && interval.contains(r_end)
                    && r_start > interval.min
                    && r_end > interval.min
            });
        let slot = self.profiles.get_mut(finger);
        match (valid, slot) {
            (true, Some(slot)) => {
                // Profiles take over from a streamed plan.
                self.plan = None;
                self.planning = None;
                *slot = Some(ActiveProfile {
                    profile: RProfile::Shaped {
                        shape: command.shape,
                        r_start,
                        r_end,
                        duration: Duration::from_millis(
                            u64::from(command.duration_20ms) * PROFILE_DURATION_UNIT_MS,
                        ),
                    },
                    started: now,
                });
            }
            _ => self.reject_command(command.finger, outbox),
        }
    }

    fn reject_command<const N: usize>(&mut self, detail: u8, outbox: &mut Outbox<N>) {
        self.reject_command_from(MessageKind::ProfileCommand, detail, outbox);
    }

    fn reject_command_from<const N: usize>(
        &mut self,
        source: MessageKind,
        detail: u8,
        outbox: &mut Outbox<N>,
    ) {
        self.statistics.frames_rejected = self.statistics.frames_rejected.wrapping_add(1);
        self.reported = self.reported.union(FaultFlags::COMMAND_REJECTED);
        let code_bit = 1u16 << FaultCode::CommandRejected.index();
        if self.reported_codes & code_bit == 0 {
            self.reported_codes |= code_bit;
            self.send_fault(FaultCode::CommandRejected, detail, source.can_id(), outbox);
        }
    }

    /// Starts planning a power grasp (profile mode): the work is done a
    /// slice at a time on the profile ticks ([`Controller::plan_slice`]);
    /// the result is sent and the stream starts when it is done.
    fn plan_grasp<const N: usize>(&mut self, request: &PlanRequest, outbox: &mut Outbox<N>) {
        let Some(planner) = self.config.planner.filter(|_| self.mode == Mode::Profile) else {
            self.reject_command_from(MessageKind::PlanRequest, 0, outbox);
            self.send(&refused_plan(PlanOutcome::Refused).into(), outbox);
            return;
        };
        let degree = core::f32::consts::PI / 180.0;
        let object = crate::planner::Cylinder {
            radius: f32::from(request.radius_decimm) * 0.1,
            x: f32::from(request.x_decimm) * 0.1,
            z: f32::from(request.z_decimm) * 0.1,
            inclination: f32::from(request.inclination_twentieth_deg) * 0.05 * degree,
        };
        // Start with the hand aligned with the axis (alpha = beta) and its
        // MCP row over it: the MCP of a finger on the palm's midline is at
        // `x + a0 R_z(beta) x`, whose offset from the axis across it is
        // `(x - x_o) cos(beta) + a0`.
        let start = [
            object.x - planner.hand.palm / object.inclination.cosine(),
            f32::from(request.inclination_twentieth_deg) * 0.05,
        ];
        let duration = f32::from(request.duration_quarter_s) * 0.25;
        self.plan = None;
        self.planning = Some(Planning {
            job: crate::planner::PlanJob::new(
                &planner.hand,
                &object,
                start,
                &planner.search,
                duration,
            ),
            ticks: 0,
        });
    }

    /// One slice of the plan in progress: at most
    /// [`PlannerConfig::fingers_per_step`] fingers wrapped. When it is done,
    /// the result goes out and the stream starts on this tick.
    fn plan_slice<const N: usize>(&mut self, outbox: &mut Outbox<N>) {
        let (Some(mut planning), Some(planner)) = (self.planning.take(), self.config.planner)
        else {
            return;
        };
        let slice = self.meter.start();
        let done = planning.job.advance(usize::from(planner.fingers_per_step));
        let ticks = self.meter.stop(Stage::PlanningSlice, slice);
        planning.ticks = planning.ticks.saturating_add(ticks);
        let Some(planned) = done else {
            self.planning = Some(planning);
            return;
        };
        self.meter.record(Stage::Planning, planning.ticks);
        let plan = match planned {
            Ok(plan) => plan,
            Err(_) => {
                self.reject_command_from(MessageKind::PlanRequest, 1, outbox);
                self.send(&refused_plan(PlanOutcome::NoPosture).into(), outbox);
                return;
            }
        };
        let degree = core::f32::consts::PI / 180.0;
        let centi = |v: f32| {
            let scaled = v * 100.0;
            if scaled.is_nan() {
                0
            } else {
                (scaled + if scaled < 0.0 { -0.5 } else { 0.5 }) as i16
            }
        };
        let result = PlanResult {
            outcome: PlanOutcome::Planned,
            x_centimm: centi(plan.posture.x),
            alpha_centideg: centi(plan.posture.alpha / degree),
            evaluations: u16::try_from(plan.search.evaluations).unwrap_or(u16::MAX),
        };
        self.send(&result.into(), outbox);
        self.plan = Some(ActivePlan { plan, sample: 0 });
    }

    /// One joint command per finger from its profile (or the rest radius),
    /// or from the streamed grasp plan.
    fn command_profiles<const N: usize>(&mut self, now: Instant, outbox: &mut Outbox<N>) {
        if let Some(active) = self.plan {
            self.command_plan(&active, outbox);
            return;
        }
        let Some(hand) = self.config.hand else {
            return;
        };
        for (finger, active) in (0u8..).zip(self.profiles) {
            let radii = match active {
                Some(active) => hand.radii_at(&active.profile, now - active.started),
                None => [hand.r_rest; 3],
            };
            let command = hand
                .wire_angles(usize::from(finger), radii)
                .ok()
                .and_then(|angles| JointCommand::from_angles(finger, false, angles));
            match command {
                Some(command) => {
                    self.send(&command.into(), outbox);
                }
                None => self.reject_command(finger, outbox),
            }
        }
    }

    /// The plan's joint angles now: index, middle and ring on the wire's
    /// fingers 1-3 as (MCP, 0, PIP, DIP); the thumb (not planned) and the
    /// little finger (not on the wire) are left out.
    fn command_plan<const N: usize>(&mut self, active: &ActivePlan, outbox: &mut Outbox<N>) {
        let period = self.config.hold_period.total_micros() as f32 * 1e-6;
        let elapsed = active.sample as f32 * period;
        if let Some(plan) = self.plan.as_mut() {
            plan.sample = plan.sample.saturating_add(1);
        }
        let sample = self.meter.start();
        let angles = active.plan.angles_at(elapsed);
        self.meter.stop(Stage::PlanSample, sample);
        let Ok(angles) = angles else {
            self.plan = None;
            self.reject_command_from(MessageKind::PlanRequest, 3, outbox);
            return;
        };
        let mdeg = |rad: f32| {
            let v = rad * (180_000.0 / core::f32::consts::PI);
            JointAngle::from_millidegrees(if v.is_nan() {
                0
            } else {
                (v + if v < 0.0 { -0.5 } else { 0.5 }) as i32
            })
        };
        for (finger, [mcp, pip, dip]) in (1u8..).zip(angles).take(FINGERS - 1) {
            let wire = [mdeg(mcp), JointAngle::ZERO, mdeg(pip), mdeg(dip)];
            if let Some(command) = JointCommand::from_angles(finger, false, wire) {
                self.send(&command.into(), outbox);
            }
        }
    }

    fn accept_pot_frame<const N: usize>(
        &mut self,
        now: Instant,
        counter: crate::e2e::AliveCounter,
        samples: &PotSamples,
        outbox: &mut Outbox<N>,
    ) {
        let Some(counts) = self.assembler.insert(counter, samples) else {
            return;
        };
        self.period_ends = Some(self.mode).filter(|&m| m != Mode::Profile);
        if let Some(done) = self.calibrator.feed(&counts, &self.config.jig) {
            self.finish_capture(done, outbox);
        }
        let calibration = self.meter.start();
        let angles = self.config.calibration.posture(&counts).channels();
        let faults = self
            .plausibility
            .check(&counts, &angles, &self.config.limits);
        self.meter.stop(Stage::Calibration, calibration);
        let mut used = angles;
        let mut held = [false; FINGERS];
        let mut usable = [true; FINGERS];
        let mut onsets = [None; CHANNELS];
        let mut previous_faults = self.channel_faults;
        let mut last_good = self.last_good;
        for (channel, ((angle, fault), ((previous, good), onset))) in (0u8..).zip(
            used.iter_mut().zip(faults).zip(
                previous_faults
                    .iter_mut()
                    .zip(last_good.iter_mut())
                    .zip(onsets.iter_mut()),
            ),
        ) {
            let finger = usize::from(channel) / JOINTS_PER_FINGER;
            match fault {
                None => *good = Some(*angle),
                Some(kind) => {
                    // Never used as if it were good: the last good angle, or
                    // no command for the finger until there is one.
                    match *good {
                        Some(last) => *angle = last,
                        None => {
                            if let Some(u) = usable.get_mut(finger) {
                                *u = false;
                            }
                        }
                    }
                    if let Some(h) = held.get_mut(finger) {
                        *h = true;
                    }
                    if *previous != Some(kind) {
                        *onset = Some(kind);
                    }
                }
            }
            *previous = fault;
        }
        self.channel_faults = previous_faults;
        self.last_good = last_good;
        for (channel, onset) in (0u8..).zip(onsets) {
            let Some(kind) = onset else { continue };
            let code = match kind {
                ChannelFault::WiperOpenOrShorted => FaultCode::SensorOpenOrShorted,
                ChannelFault::OutOfRange => FaultCode::SensorOutOfRange,
                ChannelFault::Stuck => FaultCode::SensorStuck,
            };
            // The heartbeat carries the new condition in this same step.
            self.next_heartbeat_at = Some(now);
            self.send_fault(
                code,
                channel,
                MessageKind::PotSamples(channel / 4).can_id(),
                outbox,
            );
        }
        let posture = Posture::from_channels(used);
        // The posture the hold repeated, for the way back from it.
        let held_posture = self.commanded_posture();
        self.measured = Some(posture);
        self.last_sample_at = Some(now);
        self.statistics.samples_accepted = self.statistics.samples_accepted.wrapping_add(1);
        if self.stale {
            self.stale = false;
            self.send_fault(FaultCode::ErrorReset, 0, 0, outbox);
            if let Some(from) = held_posture
                && self.mode == Mode::Exoskeleton
            {
                self.start_return(&from, &posture);
            }
        }
        if self.mode != Mode::Exoskeleton {
            self.returning = None;
            return;
        }
        // On the way back from a hold, the limited posture; the measured
        // one once they meet.
        let (commanded, limited) = self.on_the_way_back(&posture);
        if limited {
            self.last_commanded = Some(commanded);
        } else {
            self.last_commanded = None;
        }
        for (finger, angles) in (0u8..).zip(commanded.angles.iter()).take(FINGERS) {
            let index = usize::from(finger);
            if !usable.get(index).copied().unwrap_or(false) {
                continue;
            }
            let held = held.get(index).copied().unwrap_or(true);
            if let Some(command) = JointCommand::from_angles(finger, held, *angles) {
                self.send(&command.with_limited(limited).into(), outbox);
            }
        }
        // Thumb, index and middle: tracked only when none of their twelve
        // channels is faulty.
        let tracking_usable = faults.iter().take(12).all(Option::is_none);
        self.grasp_sample(&posture, tracking_usable, outbox);
    }

    fn grasp_command<const N: usize>(&mut self, command: &GraspCommand, outbox: &mut Outbox<N>) {
        let answer = match self.grasp.as_mut() {
            Some(_) if self.mode != Mode::Exoskeleton => Some(grasp::refused()),
            Some(grasp) => grasp.command(command),
            None => Some(grasp::refused()),
        };
        if let Some(result) = answer {
            if result.outcome == GraspOutcome::Refused {
                self.reject_command_from(MessageKind::GraspCommand, 0, outbox);
            }
            self.send(&result.into(), outbox);
        }
    }

    fn grasp_sample<const N: usize>(
        &mut self,
        posture: &Posture,
        usable: bool,
        outbox: &mut Outbox<N>,
    ) {
        let Some(grasp) = self.grasp.as_mut() else {
            return;
        };
        let angles: [f32; 12] = core::array::from_fn(|c| {
            let finger = posture.angles.get(c / JOINTS_PER_FINGER);
            let millideg = finger
                .and_then(|f| f.get(c % JOINTS_PER_FINGER))
                .map_or(0, |a| a.millidegrees());
            // Exact in f32 below 2^24 millidegrees.
            (millideg as f32) * (core::f32::consts::PI / 180_000.0)
        });
        match grasp.sample(angles, usable, &mut self.meter) {
            GraspEvent::None => {}
            GraspEvent::Result(result) => {
                if result.outcome == GraspOutcome::Refused {
                    self.reject_command_from(MessageKind::GraspCommand, 1, outbox);
                }
                self.send(&result.into(), outbox);
            }
            GraspEvent::Pose(frames) => self.send_pose(&frames, outbox),
        }
    }

    fn send_pose<const N: usize>(&mut self, frames: &PoseFrames, outbox: &mut Outbox<N>) {
        let held = frames.position.held;
        if held && !self.tracking_failures_reported {
            self.tracking_failures_reported = true;
            self.send_fault(
                FaultCode::TrackingHeld,
                0,
                MessageKind::ObjectPosition.can_id(),
                outbox,
            );
        } else if !held && self.tracking_failures_reported {
            self.tracking_failures_reported = false;
        }
        self.send(&frames.position.into(), outbox);
        self.send(&frames.orientation.into(), outbox);
        for joints in frames.joints {
            self.send(&joints.into(), outbox);
        }
        if let Some(class) = frames.class {
            self.send(&class.into(), outbox);
        }
    }

    fn command<const N: usize>(&mut self, posture: &Posture, held: bool, outbox: &mut Outbox<N>) {
        if self.mode != Mode::Exoskeleton {
            return;
        }
        for (finger, angles) in (0u8..).zip(posture.angles.iter()).take(FINGERS) {
            if let Some(command) = JointCommand::from_angles(finger, held, *angles) {
                self.send(&command.into(), outbox);
            }
        }
    }

    fn calibration_step<const N: usize>(
        &mut self,
        command: &CalibrationCommand,
        outbox: &mut Outbox<N>,
    ) {
        match command.action {
            CalibrationAction::CaptureZero => self.calibrator.capture_zero(command.samples),
            CalibrationAction::CaptureJig => self.calibrator.capture_jig(command.samples),
            CalibrationAction::Save => {
                self.pending_save = Some(CalibrationRecord {
                    calibration: self.config.calibration,
                });
            }
            CalibrationAction::RestoreNominal => {
                self.config.calibration = Calibration::NOMINAL;
                self.report_calibration(outbox);
            }
        }
    }

    fn finish_capture<const N: usize>(&mut self, done: CaptureDone, outbox: &mut Outbox<N>) {
        match done {
            CaptureDone::Zero => {}
            CaptureDone::Calibrated(Ok(calibration)) => {
                self.config.calibration = calibration;
                self.report_calibration(outbox);
            }
            CaptureDone::Calibrated(Err(failure)) => {
                let detail = match failure {
                    CalibrationFailure::NoZeroPose => 0xFF,
                    CalibrationFailure::NoTravel { channel }
                    | CalibrationFailure::InvalidGain { channel } => channel,
                };
                self.reported = self.reported.union(FaultFlags::CALIBRATION);
                self.send_fault(
                    FaultCode::CalibrationFailed,
                    detail,
                    MessageKind::CalibrationCommand.can_id(),
                    outbox,
                );
            }
        }
    }

    /// One [`CalibrationResult`] per channel.
    fn report_calibration<const N: usize>(&mut self, outbox: &mut Outbox<N>) {
        let channels = self.config.calibration.channels;
        for (channel, c) in (0u8..).zip(channels) {
            let gain = u32::try_from(c.gain_q16()).unwrap_or(0);
            let result = CalibrationResult {
                channel,
                applied: true,
                inverted: c.inverted(),
                saturated: gain > 0x00FF_FFFF,
                offset_counts: c.offset_counts(),
                gain_q16: gain.min(0x00FF_FFFF),
            };
            self.send(&result.into(), outbox);
        }
    }

    fn reject<const N: usize>(&mut self, error: &Error, outbox: &mut Outbox<N>) {
        let code = match error {
            Error::ExtendedId { .. } | Error::RemoteFrame { .. } | Error::UnknownId { .. } => {
                self.statistics.frames_ignored = self.statistics.frames_ignored.wrapping_add(1);
                return;
            }
            Error::WrongLength { .. } => FaultCode::LengthError,
            Error::BadCrc { .. } => FaultCode::CrcError,
            Error::ReservedBits { .. } => FaultCode::ReservedBits,
            Error::OutOfRange { .. } => FaultCode::ValueOutOfRange,
            Error::CounterRepeated { .. } | Error::CounterJump { .. } => FaultCode::SequenceError,
        };
        self.statistics.frames_rejected = self.statistics.frames_rejected.wrapping_add(1);
        self.reported = self.reported.union(code.flag());
        let code_bit = 1u16 << code.index();
        if self.reported_codes & code_bit == 0 {
            self.reported_codes |= code_bit;
            let detail = match *error {
                Error::CounterJump { delta, .. } => delta,
                Error::WrongLength { found, .. } => found,
                _ => 0,
            };
            self.send_fault(code, detail, error.id(), outbox);
        }
    }

    fn send_fault<const N: usize>(
        &mut self,
        code: FaultCode,
        detail: u8,
        source_id: u16,
        outbox: &mut Outbox<N>,
    ) {
        let fault = Fault {
            code,
            register: self.faults().bits() as u8,
            detail,
            source_id,
        };
        self.send(&fault.into(), outbox);
    }

    /// Encodes and queues `message`; false when the outbox was full.
    fn send<const N: usize>(&mut self, message: &Message, outbox: &mut Outbox<N>) -> bool {
        let encode = self.meter.start();
        let frame = self.encoder.encode(message);
        self.meter.stop(Stage::Encode, encode);
        self.push(frame, outbox)
    }

    fn push<const N: usize>(&mut self, frame: CanFrame, outbox: &mut Outbox<N>) -> bool {
        if self.bus_off {
            // Nothing can go out; by the recovery it would be stale.
            self.statistics.frames_dropped = self.statistics.frames_dropped.wrapping_add(1);
            return false;
        }
        match outbox.push(frame) {
            Ok(()) => {
                self.statistics.frames_sent = self.statistics.frames_sent.wrapping_add(1);
                true
            }
            Err(CapacityError(_dropped)) => {
                self.statistics.frames_dropped = self.statistics.frames_dropped.wrapping_add(1);
                self.reported = self.reported.union(FaultFlags::TX_OVERFLOW);
                false
            }
        }
    }
}

#[cfg(test)]
mod tests;
