//! The controller: one state machine shared by the firmware and the
//! simulator.
//!
//! ```text
//! step(now, incoming frames, outbox)      poll_at(now) -> next instant
//! receive(now, frame, outbox)             poll(now, outbox)
//! has_work() -> bool                      work(outbox) -> more due now
//! ```
//!
//! All state lives in [`Controller`], which the caller owns; time is passed
//! in; outgoing frames go into a caller-owned [`Outbox`]. The same input
//! sequence with the same instants gives the same output frames, bit for
//! bit, on every machine. [`Controller::poll_at`] says when the timers are
//! next due, so a board sleeps until then or until a frame arrives.
//! Background work (a grasp plan being computed) is not a timer: while
//! [`Controller::has_work`] is true the loop calls [`Controller::work`], a
//! slice of bounded cost at a time, between its frames, before it sleeps;
//! the work due is counted per profile period, not in time, so it too gives
//! the same frames on every machine ([`Controller::step`] does it all).
//!
//! ## Behaviour
//!
//! * **Input**: `PotSamples` frames are decoded with CRC and counter
//!   supervision, joined into complete 16-channel samples
//!   ([`SampleAssembler`]; a sample that lost one frame is completed with
//!   that group's last reading when the next sample starts, its finger
//!   flagged held; one that lost two or three is handed to the grasp
//!   tracker's reading window only, [`PartialSample`]), calibrated in fixed
//!   point into the measured
//!   [`Posture`] and checked channel by channel (`input`). A frame whose
//!   counter jumped ahead after lost frames is still used while its
//!   stream's supervision is valid (`dispatch`).
//! * **Modes** (`mode`): one state per [`Mode`], replaced whole on a mode
//!   change. In [`Mode::Exoskeleton`] every complete sample gives four
//!   `JointCommand` frames (thumb first) with the measured posture, and
//!   with the `tracking` feature the grasped object's pose (`tracking`,
//!   [`grasp`]). [`Mode::Profile`] streams radius profiles (`profile`
//!   feature) and power-grasp plans (`planner` feature) on its own tick,
//!   [`ControllerConfig::profile_period`]. [`Mode::Idle`] commands nothing.
//! * **Stale input** (`exoskeleton`): once a sample has been accepted, if no
//!   complete sample follows within [`ControllerConfig::input_timeout`], the
//!   controller sets `INPUT_STALE`, sends an `input-timeout` fault and
//!   re-sends the *last commanded* posture, flagged `held`, every
//!   [`ControllerConfig::hold_period`]: it never extrapolates. The next
//!   complete sample clears the condition, sends `error-reset`, and the
//!   commands close on the measured posture through a rate limiter
//!   ([`recovery`]).
//! * **Bad frames** (`dispatch`): length, CRC, reserved bits, range and
//!   counter errors are dropped and counted; the first of each fault code
//!   between two heartbeats sends a `Fault` frame naming the code and the
//!   offending identifier (`faults`). Frames that are not ours (unknown or
//!   extended identifiers, remote frames) are ignored, as any CAN node
//!   ignores foreign traffic.
//! * **Heartbeat**: a `Status` frame every
//!   [`ControllerConfig::heartbeat_period`], starting at the first poll.
//! * **Calibration** (`calibrating`) and the **cost table** (`metering`)
//!   on request.
//!
//! ## Features
//!
//! `profile`, `planner`, `tracking`, `recognition` and `probes` (all on by
//! default) each add one subsystem; without one, its commands are refused
//! as if its configuration were `None`, and the firmware links none of its
//! code (the exoskeleton-only build: `docs/performance.md`).
//!
//! ## Cost
//!
//! Per incoming frame: one decode (a CRC over 9 bytes, bounds-checked field
//! extraction); per complete sample: 16 fixed-point multiplications, the
//! plausibility checks and four encodes; with a grasp, one tracking
//! iteration. The instruction counts per step and mode on the target are in
//! `docs/performance.md` (`handctl bench target`).

mod assembler;
mod calibrating;
mod config;
mod configuring;
mod dispatch;
mod exoskeleton;
mod faults;
#[cfg(feature = "tracking")]
pub mod grasp;
mod heartbeat;
mod input;
mod metering;
mod mode;
mod outbox;
#[cfg(feature = "planner")]
mod plan_stream;
mod planning;
#[cfg(feature = "probes")]
mod probe;
mod profile;
pub mod recovery;
mod tracking;
mod transport;

pub use assembler::{
    Assembled, AssembledSample, FilledGroup, MAX_FILL_AGE, PartialSample, SampleAssembler,
};
pub use calibrating::CALIBRATION_ABANDONED;
#[cfg(feature = "planner")]
pub use config::PlannerConfig;
pub use config::{Boot, ControllerConfig, SUPERVISION_WINDOW};
#[cfg(feature = "tracking")]
pub use grasp::{GraspConfig, GraspEvent, GraspSession};
pub use outbox::{CapacityError, Outbox};
#[cfg(feature = "planner")]
pub use plan_stream::PRESHAPE_SAMPLES;
pub use transport::TransportEvent;

use crate::CanFrame;
use crate::acquisition::{CalibrationRecord, ChannelFault, PlausibilityMonitor, TwoPoseCalibrator};
use crate::calibration::Calibration;
use crate::cost::Meter;
use crate::e2e::{AliveCounter, Supervision};
use crate::posture::{JointAngle, Posture};
use crate::settings::Settings;
use crate::time::Instant;
use crate::wire::{CHANNELS, Decoder, Encoder, FaultFlags, Mode};
use mode::ModeState;

/// An outbox capacity that no step of the current modes can exceed.
pub const RECOMMENDED_OUTBOX: usize = 40;

/// Counters since start, for diagnostics (the wire carries 16-bit copies).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Statistics {
    /// Frames handed to the controller.
    pub frames_received: u32,
    /// Frames dropped by the decoder for a protocol error.
    pub frames_rejected: u32,
    /// Frames that were not handctl traffic.
    pub frames_ignored: u32,
    /// Complete samples accepted (filled ones included).
    pub samples_accepted: u32,
    /// Samples that lost one frame and were completed with that group's
    /// last reading.
    pub samples_filled: u32,
    /// Samples that lost two or three frames, handed to the grasp tracker
    /// only ([`PartialSample`]).
    pub samples_partial: u32,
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
    /// The current mode and what it keeps.
    mode: ModeState,
    decoder: Decoder,
    encoder: Encoder,
    assembler: SampleAssembler,
    /// The alive counter of the last sample accepted (a partial one
    /// included) and when it was handed out.
    last_sample_counter: Option<(AliveCounter, Instant)>,
    measured: Option<Posture>,
    next_heartbeat_at: Option<Instant>,
    /// Fault flags seen since the last heartbeat.
    reported: FaultFlags,
    /// Fault codes already sent since the last heartbeat, one bit each.
    reported_codes: u16,
    /// Frames a full outbox refused since the last `tx-overflow` fault
    /// frame, reported at the next call that has room for it.
    overflowed: u32,
    statistics: Statistics,
    /// Each finger's radius profile, played in profile mode.
    #[cfg(feature = "profile")]
    profiles: [Option<profile::ActiveProfile>; crate::wire::FINGERS],
    calibrator: TwoPoseCalibrator,
    plausibility: PlausibilityMonitor,
    channel_faults: [Option<ChannelFault>; CHANNELS],
    last_good: [Option<JointAngle>; CHANNELS],
    pending_save: Option<CalibrationRecord>,
    /// A `SettingRequest` asked for the pending save: answer it when the
    /// board reports the store's outcome.
    save_answer_owed: bool,
    /// The settings in use and written since.
    settings: Settings,
    /// Settings were written that are not applied yet.
    settings_pending: bool,
    /// The grasp's contact heights, box and tracker (exoskeleton mode).
    #[cfg(feature = "tracking")]
    grasp: Option<GraspSession>,
    /// A held pose has been reported since the last good one.
    tracking_failures_reported: bool,
    pot_supervision: Supervision<SUPERVISION_WINDOW>,
    /// The potentiometer stream's E2E state is not valid.
    input_invalid: bool,
    /// The transport is bus-off: nothing is sent until it recovers.
    bus_off: bool,
    meter: Meter,
    /// Ticks of the controller's calls since the last period ended.
    period_ticks: u32,
    /// The mode whose period the current call ends, if it ends one.
    period_ends: Option<Mode>,
    footprint_requested: bool,
    /// Set from a boot without a calibration until one is applied.
    uncalibrated: bool,
    /// Heartbeats left that report the watchdog's reset.
    watchdog_heartbeats: u8,
}

/// Heartbeats that say the controller was reset by its watchdog: the first
/// second's at the default 10 Hz.
const WATCHDOG_HEARTBEATS: u8 = 10;

/// A fresh controller's fields from `config`, written once:
/// [`Controller::new`] builds the struct from them ([`struct_of`]) and
/// [`Controller::restart`] assigns them in place ([`assigned_to`]), so that
/// a restart needs no second `Controller` (7.7 KiB) on the stack. A field
/// missing here fails `new`'s build.
macro_rules! fresh_fields {
    ($config:ident, $make:ident!($($target:tt)*)) => {
        $make! { ($($target)*) $config;
            #[cfg(feature = "tracking")]
            grasp: $config.grasp.map(GraspSession::new),
            tracking_failures_reported: false,
            pot_supervision: Supervision::new($config.supervision),
            input_invalid: false,
            bus_off: false,
            meter: Meter::new(),
            period_ticks: 0,
            period_ends: None,
            footprint_requested: false,
            uncalibrated: $config.boot.uncalibrated,
            watchdog_heartbeats: if $config.boot.watchdog_reset {
                WATCHDOG_HEARTBEATS
            } else {
                0
            },
            config: $config,
            mode: ModeState::start($config.initial_mode, Instant::ZERO),
            decoder: Decoder::new($config.node, $config.max_counter_delta),
            encoder: Encoder::new_const($config.node),
            assembler: SampleAssembler::new(),
            last_sample_counter: None,
            measured: None,
            next_heartbeat_at: None,
            reported: FaultFlags::NONE,
            reported_codes: 0,
            overflowed: 0,
            #[cfg(feature = "profile")]
            profiles: [None; crate::wire::FINGERS],
            calibrator: TwoPoseCalibrator::new(),
            plausibility: PlausibilityMonitor::new(),
            channel_faults: [None; CHANNELS],
            last_good: [None; CHANNELS],
            pending_save: None,
            save_answer_owed: false,
            settings: Settings::of(&$config),
            settings_pending: false,
            statistics: Statistics {
                frames_received: 0,
                frames_rejected: 0,
                frames_ignored: 0,
                samples_accepted: 0,
                samples_filled: 0,
                samples_partial: 0,
                frames_sent: 0,
                frames_dropped: 0,
                frames_untrusted: 0,
            },
        }
    };
}

/// The struct of [`fresh_fields`].
macro_rules! struct_of {
    (() $config:ident; $($(#[$attr:meta])* $field:ident : $value:expr),* $(,)?) => {
        Controller { $($(#[$attr])* $field: $value,)* }
    };
}

/// [`fresh_fields`] assigned to `target`'s fields, one by one.
macro_rules! assigned_to {
    (($target:expr) $config:ident; $($(#[$attr:meta])* $field:ident : $value:expr),* $(,)?) => {
        $($(#[$attr])* {
            $target.$field = $value;
        })*
    };
}

impl Controller {
    /// A controller in `config.initial_mode` with no measured posture.
    pub fn new(config: ControllerConfig) -> Self {
        fresh_fields!(config, struct_of!())
    }

    /// Starts afresh with `config`, in place: what `*self =
    /// Controller::new(config)` does (the cycle counter too is the
    /// default's again), without a second controller on the stack.
    #[inline(never)]
    pub fn restart(&mut self, config: ControllerConfig) {
        fresh_fields!(config, assigned_to!(self));
    }

    /// The current mode.
    pub const fn mode(&self) -> Mode {
        self.mode.mode()
    }

    /// The last measured posture, if any sample was accepted.
    pub const fn measured_posture(&self) -> Option<&Posture> {
        self.measured.as_ref()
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

    /// Handles every frame of `incoming` at `now`, then the timers
    /// ([`Controller::poll`]) and the background work due
    /// ([`Controller::work`]); the outbox takes what all of it sends.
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
        while self.work(outbox) {}
    }

    /// Handles one frame received at `now`.
    pub fn receive<const N: usize>(
        &mut self,
        now: Instant,
        frame: &CanFrame,
        outbox: &mut Outbox<N>,
    ) {
        let call = self.meter.start();
        self.report_overflow(outbox);
        if let Some((samples, counter)) = self.handle(now, frame, outbox) {
            self.accept_pot_frame(now, counter, &samples, outbox);
        }
        let ticks = self.meter.elapsed(call);
        self.close_call(ticks);
    }

    /// Runs the timers due at `now`: the profile tick, input timeout and
    /// held posture, heartbeat. [`Controller::poll_at`] says when next.
    pub fn poll<const N: usize>(&mut self, now: Instant, outbox: &mut Outbox<N>) {
        let call = self.meter.start();
        self.report_overflow(outbox);
        if self.settings_pending {
            self.apply_settings();
        }
        self.timers(now, outbox);
        let ticks = self.meter.elapsed(call);
        self.close_call(ticks);
    }
}

#[cfg(test)]
mod tests;
