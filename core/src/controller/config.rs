//! The controller's settings, fixed at start-up.

use crate::acquisition::{Jig, PlausibilityLimits};
use crate::calibration::Calibration;
use crate::e2e::SupervisionConfig;
use crate::time::Duration;
use crate::wire::{Mode, NodeId};

#[cfg(feature = "tracking")]
use super::grasp::GraspConfig;
use super::recovery::ReturnLimits;
#[cfg(feature = "profile")]
use crate::joint_model::WrapHandModel;

/// Frames in the potentiometer stream's supervision window (four samples).
pub const SUPERVISION_WINDOW: usize = 16;

/// Settings fixed at start-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// The controller's node on the bus: every identifier it sends and
    /// accepts derives from it (`handctl_wire::node`).
    pub node: NodeId,
    /// The bus's bit rate in kbit/s, as the board set it: a setting the
    /// controller reports and stores, not one it uses.
    pub bitrate_kbit: u16,
    /// Per-channel gain, offset and sign.
    pub calibration: Calibration,
    /// Longest gap between complete samples before the input is stale.
    pub input_timeout: Duration,
    /// How often the held posture is re-sent while the input is stale.
    pub hold_period: Duration,
    /// The period of [`Mode::Profile`]: one joint command per finger, and
    /// a share of a plan in progress in the idle time, per tick.
    pub profile_period: Duration,
    /// Interval between `Status` frames.
    pub heartbeat_period: Duration,
    /// Counter steps accepted between two frames of a stream (1 = no loss).
    pub max_counter_delta: u8,
    /// The mode after reset.
    pub initial_mode: Mode,
    /// The wrap-model hand of [`Mode::Profile`]; `None` refuses profiles.
    #[cfg(feature = "profile")]
    pub hand: Option<WrapHandModel<f32>>,
    /// The calibration jig's second pose.
    pub jig: Jig,
    /// Limits of the per-channel plausibility checks.
    pub limits: PlausibilityLimits,
    /// The grasp tracker of [`Mode::Exoskeleton`]; `None` refuses grasps.
    #[cfg(feature = "tracking")]
    pub grasp: Option<GraspConfig>,
    /// The power-grasp planner of [`Mode::Profile`]; `None` refuses plans.
    #[cfg(feature = "planner")]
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
    /// How the controller came to start, as its board saw it: reported in
    /// the heartbeats (`UNCALIBRATED`, `WATCHDOG_RESET`).
    pub boot: Boot,
}

/// What a board knows about the start: said on the bus, because a user
/// who sees a hand behave oddly must be able to tell why.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Boot {
    /// The board's persistent store held no valid calibration record, so
    /// the controller runs on the nominal one.
    pub uncalibrated: bool,
    /// The board was reset by its watchdog.
    pub watchdog_reset: bool,
}

impl Default for ControllerConfig {
    /// Node 1 at 500 kbit/s, 50 Hz input: 60 ms (three periods) timeout,
    /// 20 ms hold and profile periods, 10 Hz heartbeat, two lost frames
    /// tolerated, nominal
    /// calibration, the case-study hand of seed 000 for profiles, the
    /// average adult hand for tracking, Table I's hand for plans.
    ///
    /// Always inlined: a board's start then builds its configuration in
    /// place, with no 1.2 KiB temporary on the stack.
    #[inline(always)]
    fn default() -> Self {
        ControllerConfig {
            node: NodeId::DEFAULT,
            bitrate_kbit: 500,
            calibration: Calibration::NOMINAL,
            input_timeout: Duration::from_millis(60),
            hold_period: Duration::from_millis(20),
            profile_period: Duration::from_millis(20),
            heartbeat_period: Duration::from_millis(100),
            max_counter_delta: 3,
            initial_mode: Mode::Exoskeleton,
            #[cfg(feature = "profile")]
            hand: WrapHandModel::case_study().ok(),
            jig: Jig::DEFAULT,
            limits: PlausibilityLimits::DEFAULT,
            #[cfg(feature = "tracking")]
            grasp: Some(GraspConfig::average_adult()),
            #[cfg(feature = "planner")]
            planner: Some(PlannerConfig::table_i()),
            supervision: SupervisionConfig::POT_STREAM,
            return_limits: ReturnLimits::DEFAULT,
            sample_period: Duration::from_millis(20),
            boot: Boot {
                uncalibrated: false,
                watchdog_reset: false,
            },
        }
    }
}

/// The power-grasp planner's settings (seed 001).
#[cfg(feature = "planner")]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerConfig {
    /// The hand.
    pub hand: crate::planner::PlannerHand<f32>,
    /// How the posture is searched (the global search: a scan of the
    /// fingers' reach, then Nelder-Mead from its best minima; for
    /// `Fminsearch` the controller starts each request from the hand
    /// aligned with the axis, its MCP row over it, whatever `start` says).
    pub method: crate::planner::SearchMethod<f32>,
    /// The local searches' tolerances and budget.
    pub search: crate::solver::NelderMeadOptions,
    /// Units of work per call of [`crate::controller::Controller::work`]:
    /// the slice of background work between two looks at the bus. A unit
    /// is a finger wrap (one finger's share of eq. (1), about 36 000
    /// instructions on the M4F, docs/performance.md) or, once the search is
    /// done, the check of [`crate::planner::SPIRAL_SAMPLES_PER_UNIT`]
    /// samples of a spiral.
    pub fingers_per_step: u16,
    /// Units of work per profile period in the loop's idle time: the
    /// share of a period a plan in progress may take, outside the period's
    /// step. Counted in units, not time, so that every board and the
    /// in-process controller give the same frames at the same instants.
    pub fingers_per_period: u16,
}

#[cfg(feature = "planner")]
impl PlannerConfig {
    /// Table I's hand, the global search, Nelder-Mead with tolerances of 0.001 mm
    /// and 0.001 degree (a tenth of the `PlanResult`'s resolution; `f32`
    /// resolves eq. (1) near 756 mm to 6e-5 mm, so `fminsearch`'s 1e-4 would
    /// spend its last iterations on rounding); two fingers a slice, 56 a
    /// period: a period's share is at most about 2.3 M instructions, 13 ms
    /// of the F446's 20 ms at 180 MHz, and the shipped plans (about 360
    /// fingers) are done in seven periods (docs/performance.md). The stream
    /// (the pre-shape) starts at the first tick after the request either
    /// way.
    pub fn table_i() -> Self {
        PlannerConfig {
            hand: crate::planner::PlannerHand::table_i(),
            method: crate::planner::SearchMethod::global(),
            search: crate::solver::NelderMeadOptions {
                x_tolerance: 1e-3,
                f_tolerance: 1e-3,
                ..crate::solver::NelderMeadOptions::fminsearch(2)
            },
            fingers_per_step: 2,
            fingers_per_period: 56,
        }
    }
}
