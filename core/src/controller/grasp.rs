//! Grasp tracking in [`super::Mode::Exoskeleton`] (seed 003, section 3):
//! the initial grasp on command, then the object's pose every sample.
//!
//! 1. The host sends the contact heights ([`GraspHeights`]), for a box its
//!    known dimensions ([`GraspBox`]), then a [`GraspCommand`].
//! 2. The controller averages the next `samples` samples of thumb, index
//!    and middle, guesses the object from the fingertips
//!    ([`guess_initial_grasp`]), then solves the initial grasp
//!    ([`InitialGraspSolve`]) one iteration per sample, answering each
//!    sample with a [`GraspResult`] `Solving` until the outcome (about
//!    60 000 instructions a sample on the target, where the whole solve in
//!    one sample was 0.5-0.65 M).
//! 3. From the next sample on, each sample makes one tracking step on the
//!    joint angles of the sample [`GraspConfig::lag`] periods before it,
//!    smoothed by the quadratic through the last [`TRACKING_WINDOW`]
//!    samples ([`WindowFit`]), or on the newest sample's where the fit
//!    there is not supported (after a long gap); then, until the lag is
//!    back, each sample describes that sample again, its step solved again
//!    from the state before it ([`Tracker::refine_pulled`]: the lag comes
//!    back one period a sample, and the step across the gap gets the
//!    samples' iterations). The step across a gap to the newest sample is
//!    not answered: one Newton iteration from that far is degrees off
//!    (docs/reliability.md), so its sample is first described by the next
//!    sample, at lag 1, after its second iteration; the controller sends
//!    [`ObjectPosition`], [`ObjectOrientation`] (which carries the lag of
//!    the sample described) and the two [`SolvedJoints`] frames. A step
//!    that does not converge, or a sample with a faulty channel among the
//!    twelve, repeats the last good pose flagged held (the faulty sample
//!    stays out of the window); the next attempt starts from where the
//!    failed one got to, and the next good step recovers.
//!
//! Arithmetic is `f32`, as on the target's FPU.

use crate::acquisition::window_fit::MAX_BRACKET;
use crate::acquisition::{AlphaBeta, BiasTest, Smoother, WindowFit};
use crate::cost::{Meter, Stage};
use crate::grasp::tracking::{
    CASE_1, CASE_2, MEASUREMENT_PULL, TrackState, Tracker, UnknownJoints, WINDOWED_PULL,
};
use crate::grasp::{InitialGraspSolve, ObjectShape, guess_initial_grasp};
use crate::kinematics::FingerGeometry;
use crate::solver::LmOptions;
use crate::wire::{
    GraspAction, GraspBox, GraspClassReport, GraspCommand, GraspHeights, GraspOutcome, GraspResult,
    GraspShape, ObjectOrientation, ObjectPosition, POSE_LAG_MAX, SolvedJoints, UnknownSet,
    to_i16_units,
};

/// The grasp tracker's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspConfig {
    /// Thumb, index and middle of the hand (the exoskeleton's isomorph).
    pub fingers: [FingerGeometry<f32>; 3],
    /// Sample periods between the newest sample and the one each tracking
    /// step describes, at most [`POSE_LAG_MAX`] (and half the window): the
    /// readings are fitted by a quadratic over the last
    /// [`TRACKING_WINDOW`] samples and the fit is read `lag` periods back.
    /// Less after a long gap (the newest sample is described, and each
    /// step describes a sample at least one period after the last one, so
    /// the lag comes back as samples are lost) and 0 makes the tracker
    /// causal; more lag, less noise (docs/kinematics.md has the sweep).
    pub lag: u8,
    /// The reading window's bias test against fast motion
    /// ([`WindowFit::fit_tested`]): the newest samples of its short fit,
    /// 0 for none (the whole window's quadratic alone).
    pub short_window: u8,
    /// Standard deviations of the two fits' difference, from the readings'
    /// noise, within which the whole window's fit stands.
    pub bias_sigmas: f32,
    /// The initial grasp's solver.
    pub initial: LmOptions,
}

impl GraspConfig {
    /// The built-in average adult hand, [`TRACKING_LAG`], and 60
    /// iterations for the initial grasp with `f32` tolerances.
    pub fn average_adult() -> Self {
        GraspConfig {
            fingers: crate::kinematics::LmsHand::average_adult().tracking_fingers(),
            lag: TRACKING_LAG,
            short_window: SHORT_WINDOW,
            bias_sigmas: BIAS_SIGMAS,
            initial: LmOptions {
                max_iterations: 60,
                residual_tolerance: 1e-4,
                step_tolerance: 1e-6,
                initial_lambda: 1e-3,
                acceptable_residual: 0.05,
                gradient_tolerance: 1e-6,
                cost_tolerance: 1e-4,
                max_trials: 16,
            },
        }
    }
}

/// Frames one tracking step sends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseFrames {
    /// Position.
    pub position: ObjectPosition,
    /// Orientation.
    pub orientation: ObjectOrientation,
    /// The six re-solved joints.
    pub joints: [SolvedJoints; 2],
    /// The grasp recognised from the tracked fingertip contacts (fresh
    /// steps only).
    pub class: Option<GraspClassReport>,
}

/// What a sample produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GraspEvent {
    /// Nothing to send.
    None,
    /// The initial grasp finished (or was refused).
    Result(GraspResult),
    /// One tracking step.
    Pose(PoseFrames),
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Capture {
    command: GraspCommand,
    sum: [f32; 12],
    count: u8,
    /// The first sample, and the sums of the later ones' differences from
    /// it and of their squares: the readings' noise while the hand holds
    /// still, without the cancellation of squares of whole angles.
    first: [f32; 12],
    deviations: [f32; 12],
    squares: [f32; 12],
}

impl Capture {
    /// Takes a sample of the hold.
    fn add(&mut self, angles: [f32; 12]) {
        for (s, a) in self.sum.iter_mut().zip(angles) {
            *s += a;
        }
        if self.count == 0 {
            self.first = angles;
        }
        for (((d, q), a), f) in (self.deviations.iter_mut())
            .zip(&mut self.squares)
            .zip(angles)
            .zip(self.first)
        {
            *d += a - f;
            *q += (a - f) * (a - f);
        }
        self.count = self.count.saturating_add(1);
    }

    /// The readings' variance (rad^2) over the samples captured, pooled
    /// over the twelve channels, at least [`NOISE_FLOOR_VARIANCE`].
    fn noise_variance(&self) -> f32 {
        let n = f32::from(self.count);
        if n < 2.0 {
            return NOISE_FLOOR_VARIANCE;
        }
        let pooled: f32 = (self.deviations.iter().zip(&self.squares))
            .map(|(d, q)| (q - d * d / n) / (n - 1.0))
            .sum::<f32>()
            / 12.0;
        if pooled.is_finite() {
            pooled.max(NOISE_FLOOR_VARIANCE)
        } else {
            NOISE_FLOOR_VARIANCE
        }
    }
}

/// The least noise variance the bias test assumes (rad^2): the
/// quantisation of a count of the exoskeleton's nominal potentiometer (300
/// degrees over 4096 counts), `LSB^2 / 12`.
pub const NOISE_FLOOR_VARIANCE: f32 = 1.278e-3 * 1.278e-3 / 12.0;

/// The default [`GraspConfig::short_window`] (docs/kinematics.md, "Fast
/// motion"): the newest 15 samples, the lag of 7 at their middle.
pub const SHORT_WINDOW: u8 = 15;

/// The default [`GraspConfig::bias_sigmas`] (docs/kinematics.md, "Fast
/// motion", has the sweep).
pub const BIAS_SIGMAS: f32 = 3.0;

/// An initial grasp being solved, one iteration per sample.
#[derive(Clone, Copy, Debug)]
struct Solving {
    solve: InitialGraspSolve<f32>,
    command: GraspCommand,
    shape: ObjectShape<f32>,
    mean: [f32; 12],
    /// [`Capture::noise_variance`].
    noise_variance: f32,
}

/// Where a grasp is: one at a time, so they share their storage.
#[derive(Clone, Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "the phases share one storage on purpose; boxing would need a heap"
)]
enum Phase {
    /// No grasp.
    Idle,
    /// Averaging the readings for the initial grasp.
    Capturing(Capture),
    /// The initial grasp being solved.
    Solving(Solving),
    /// The object tracked.
    Tracking(Tracking),
}

/// An object being tracked: the tracker and the readings that feed it.
#[derive(Clone, Debug)]
struct Tracking {
    tracker: Tracker<f32>,
    set: UnknownSet,
    window: WindowFit<3, 4, TRACKING_WINDOW>,
    /// Where the window's quadratic is biased by a fast motion, the newest
    /// samples' is taken ([`WindowFit::fit_tested`]).
    bias_test: BiasTest,
    /// The newest sample's estimate where the window's is not supported.
    causal: Smoother<f32, 12>,
    /// Periods since the last sample `causal` took (partial samples and
    /// faulty ones it does not take), which its next update predicts over.
    causal_pending: u8,
    /// Periods from the sample the last good step described to the newest.
    since_described: u16,
    /// After a step that described the newest sample (the window not
    /// supporting one further back): what the steps catching up solve
    /// again.
    refinable: Option<Refinable>,
}

/// A step to the newest sample, which the samples after it solve again
/// ([`Tracker::refine_pulled`]).
#[derive(Clone, Copy, Debug)]
struct Refinable {
    /// The state before the step.
    before: TrackState<f32>,
    /// The periods it spanned.
    periods: u8,
    /// Its readings and their pull, for the samples where the window does
    /// not support its sample.
    readings: [[f32; 4]; 3],
    pull: f32,
    /// A step across a gap, not answered yet: the next sample that solves
    /// it again describes its sample, even a partial one.
    unanswered: bool,
}

/// The grasp state of the controller.
#[derive(Clone, Debug)]
pub struct GraspSession {
    config: GraspConfig,
    heights: Option<[f32; 3]>,
    box_dims: Option<[f32; 3]>,
    phase: Phase,
    /// [`GraspConfig::lag`], clamped.
    lag: u8,
    last: Option<PoseFrames>,
}

/// Samples in the tracker's reading window (0.62 s at 50 Hz; the window is
/// 816 bytes, in the tracking phase only).
pub const TRACKING_WINDOW: usize = 31;
/// Damped solves of the initial grasp a sample at most
/// ([`InitialGraspSolve::advance_within`]): a sample while the initial
/// grasp is solved costs one Jacobian and at most this many damped 15 x 15
/// solves and residuals, whatever the damping needs; an iteration that
/// needs more goes on in the next sample (up to `max_trials`, 16, in all).
/// The shipped scenarios need 1 in every iteration; their objects placed
/// anew (each nominal joint moved by up to 0.2 rad, the nominal dimension
/// by up to 30 %) needed 1 in nearly every iteration, 5 at most.
pub const INITIAL_GRASP_TRIALS: u32 = 2;

/// The default [`GraspConfig::lag`]: 7 periods, 0.14 s at 50 Hz.
pub const TRACKING_LAG: u8 = 7;

/// `lag` clamped to what the frames carry and to the window's middle.
fn clamped(lag: u8) -> u8 {
    let middle = u8::try_from(TRACKING_WINDOW / 2).unwrap_or(u8::MAX);
    lag.min(POSE_LAG_MAX).min(middle)
}

const CENTIMM: f32 = 0.01;
const CENTIDEG_RAD: f32 = 0.01 * core::f32::consts::PI / 180.0;

fn unknown_joints(set: UnknownSet) -> UnknownJoints {
    match set {
        UnknownSet::Case1 => CASE_1,
        UnknownSet::Case2 => CASE_2,
    }
}

fn as_fingers(flat: [f32; 12]) -> [[f32; 4]; 3] {
    core::array::from_fn(|f| core::array::from_fn(|j| flat.get(4 * f + j).copied().unwrap_or(0.0)))
}

impl GraspSession {
    /// No grasp, nothing known.
    pub fn new(config: GraspConfig) -> Self {
        GraspSession {
            config,
            heights: None,
            box_dims: None,
            phase: Phase::Idle,
            lag: clamped(config.lag),
            last: None,
        }
    }

    /// True from a grasp command until the grasp is released or fails: the
    /// readings captured, the initial grasp solved or the object tracked.
    pub fn busy(&self) -> bool {
        !matches!(self.phase, Phase::Idle)
    }

    /// A new hand for the grasps to come, keeping the heights and box the
    /// host gave (not while [`GraspSession::busy`]).
    pub fn reconfigure(&mut self, config: GraspConfig) {
        if !self.busy() {
            self.config = config;
            self.lag = clamped(config.lag);
            self.last = None;
        }
    }

    /// True while an object is tracked.
    pub fn tracking(&self) -> bool {
        matches!(self.phase, Phase::Tracking(..))
    }

    /// The tracker's state, while tracking.
    pub fn state(&self) -> Option<&TrackState<f32>> {
        self.tracker().map(Tracker::state)
    }

    /// The tracker, while tracking: its state, the fingers and the
    /// surfaces under them (the initial grasp's estimate of the object).
    pub fn tracker(&self) -> Option<&Tracker<f32>> {
        match &self.phase {
            Phase::Tracking(tracking) => Some(&tracking.tracker),
            _ => None,
        }
    }

    /// The lag of the poses this session reports ([`GraspConfig::lag`]
    /// as clamped).
    pub fn lag(&self) -> u8 {
        self.lag
    }

    /// Stores the contact heights.
    pub fn set_heights(&mut self, heights: &GraspHeights) {
        self.heights = Some(heights.heights_centimm.map(|h| f32::from(h) * CENTIMM));
    }

    /// Stores the box dimensions.
    pub fn set_box(&mut self, dims: &GraspBox) {
        self.box_dims = Some(
            [
                dims.length_centimm,
                dims.height_centimm,
                dims.thumb_offset_centimm,
            ]
            .map(|v| f32::from(v) * CENTIMM),
        );
    }

    /// Stops everything (mode change).
    pub fn stop(&mut self) {
        self.phase = Phase::Idle;
        self.last = None;
    }

    /// Handles a command; a refusal or a release is answered at once.
    pub fn command(&mut self, command: &GraspCommand) -> Option<GraspResult> {
        match command.action {
            GraspAction::Release => {
                self.phase = Phase::Idle;
                self.last = None;
                Some(result(GraspOutcome::Released, 0, 0.0, 0.0))
            }
            GraspAction::Grasp => {
                let ready = self.heights.is_some()
                    && (command.shape != GraspShape::Parallelepiped || self.box_dims.is_some());
                if !ready {
                    return Some(result(GraspOutcome::Refused, 0, 0.0, 0.0));
                }
                self.last = None;
                self.phase = Phase::Capturing(Capture {
                    command: *command,
                    sum: [0.0; 12],
                    count: 0,
                    first: [0.0; 12],
                    deviations: [0.0; 12],
                    squares: [0.0; 12],
                });
                None
            }
        }
    }

    fn shape(&self, shape: GraspShape) -> Option<ObjectShape<f32>> {
        let [a, b, c] = self.heights?;
        Some(match shape {
            GraspShape::Cylinder => ObjectShape::Cylinder { a, b, c },
            GraspShape::Sphere => ObjectShape::Sphere { a, b, c },
            GraspShape::Parallelepiped => {
                let [length, height, e] = self.box_dims?;
                ObjectShape::Parallelepiped {
                    length,
                    height,
                    e,
                    a,
                    b,
                    c,
                }
            }
        })
    }

    /// One sample of the twelve joints (radians) of thumb, index and
    /// middle; `usable` is false when one of their channels is faulty;
    /// `ages` the age in periods of each finger's reading (0 when its frame
    /// came, else its four angles are a stand-in that old, which the
    /// reading window leaves out; where the window does not support the
    /// sample described and a stand-in is older than the window bridges,
    /// [`MAX_BRACKET`], the pose is held rather than estimated from it);
    /// `partial` for a sample that lost two or three frames, which the
    /// window takes but which is answered only where the window supports
    /// the sample described at the full lag (no estimate of the newest
    /// sample from its stand-ins, no held pose), and which the initial
    /// grasp does not take; `periods` is the sample periods since the last
    /// sample (more than 1 after lost samples: the gap is a gap in the
    /// reading window, and the tracking step starts from the motion of
    /// that many periods).
    pub fn sample(
        &mut self,
        angles: [f32; 12],
        usable: bool,
        ages: [u8; 3],
        partial: bool,
        periods: u8,
        meter: &mut Meter,
    ) -> GraspEvent {
        if partial && !matches!(self.phase, Phase::Tracking(_)) {
            return GraspEvent::None;
        }
        if let Phase::Capturing(capture) = &mut self.phase {
            if !usable {
                self.phase = Phase::Idle;
                return GraspEvent::Result(result(GraspOutcome::Refused, 0, 0.0, 0.0));
            }
            capture.add(angles);
            if capture.count < capture.command.samples {
                return GraspEvent::None;
            }
            let n = f32::from(capture.count);
            let mean = capture.sum.map(|s| s / n);
            let command = capture.command;
            let noise_variance = capture.noise_variance();
            self.phase = Phase::Idle;
            let initial = meter.start();
            let result = self.start_initial_grasp(&command, mean, noise_variance);
            meter.stop(Stage::InitialGrasp, initial);
            return GraspEvent::Result(result);
        }
        if matches!(self.phase, Phase::Solving(_)) {
            let initial = meter.start();
            let result = self.advance_initial_grasp();
            meter.stop(Stage::InitialGrasp, initial);
            return GraspEvent::Result(result);
        }
        let Phase::Tracking(tracking) = &mut self.phase else {
            return GraspEvent::None;
        };
        let set = tracking.set;
        tracking.since_described = tracking
            .since_described
            .saturating_add(u16::from(periods.max(1)));
        if !usable {
            tracking.window.skip(periods);
            tracking.causal_pending = tracking.causal_pending.saturating_add(periods.max(1));
            if partial {
                return GraspEvent::None;
            }
            let since = tracking.since_described;
            return self.held(since);
        }
        let present = ages.map(|age| age == 0);
        tracking.window.push(as_fingers(angles), present, periods);
        // The causal estimate is of whole samples (its stand-ins at most
        // `MAX_FILL_AGE` old); a partial sample's periods count towards the
        // next one's.
        let causal_periods = tracking.causal_pending.saturating_add(periods.max(1));
        if partial {
            tracking.causal_pending = causal_periods;
        } else {
            tracking.causal_pending = 0;
        }
        let causal = if partial {
            tracking.causal.value()
        } else {
            tracking.causal.update_after(angles, causal_periods)
        };
        // Catching up: the sample described last is within the lag of the
        // newest (a step described the newest sample, the window not
        // supporting one further back), so it is described again, its step
        // solved again from the state before it with the window's fit at it
        // once the window supports it: the lag comes back one period a
        // sample, and the step across a gap gets the iterations of the
        // samples after it.
        let catching_up = tracking.since_described <= u16::from(self.lag);
        let (outcome, lag, across_gap) = if let Some(again) =
            tracking.refinable.as_ref().filter(|_| catching_up)
        {
            // A partial sample answers only at the full lag, or a step
            // across a gap that was not answered.
            if partial && !again.unanswered {
                return GraspEvent::None;
            }
            let age = u8::try_from(tracking.since_described).unwrap_or(u8::MAX);
            let readings = tracking
                .window
                .fit_tested(age, &tracking.bias_test)
                .unwrap_or(again.readings);
            let step = meter.start();
            let outcome =
                tracking
                    .tracker
                    .refine_pulled(&again.before, again.periods, readings, again.pull);
            let ticks = meter.stop(Stage::Tracking, step);
            meter.record_many(Stage::TrackingIteration, outcome.iterations, ticks);
            // Answered now, held or not, unless a partial sample holds.
            if let Some(again) = tracking.refinable.as_mut()
                && !(partial && outcome.held)
            {
                again.unanswered = false;
            }
            (outcome, age, false)
        } else {
            // The sample `lag` back, at least one period after the last
            // one described; the newest where the fit is not supported
            // there.
            let latest =
                u8::try_from(tracking.since_described.saturating_sub(1)).unwrap_or(u8::MAX);
            let lag = self.lag.min(latest);
            // A partial sample answers only at the full lag.
            if partial && lag < self.lag {
                return GraspEvent::None;
            }
            let fit = if lag > 0 {
                tracking.window.fit_tested(lag, &tracking.bias_test)
            } else {
                None
            };
            let (smoothed, lag) = match fit {
                Some(fit) => (fit, lag),
                None if partial => return GraspEvent::None,
                // The newest sample from a stand-in older than the window
                // bridges would be a guess at where the finger went: held.
                None if ages.iter().any(|&age| age > MAX_BRACKET) => {
                    let since = tracking.since_described;
                    return self.held(since);
                }
                None => (as_fingers(causal), 0),
            };
            let periods =
                u8::try_from(tracking.since_described - u16::from(lag)).unwrap_or(u8::MAX);
            let step = meter.start();
            // The window's readings are pulled weakly in a step of one
            // period and as they come across a gap (`WINDOWED_PULL`).
            let pull = if periods > 1 {
                MEASUREMENT_PULL
            } else {
                WINDOWED_PULL
            } as f32;
            // Only a step to the newest sample is solved again.
            let before = (lag == 0).then(|| *tracking.tracker.state());
            let outcome = tracking.tracker.step_pulled(smoothed, periods, pull);
            let ticks = meter.stop(Stage::Tracking, step);
            meter.record_many(Stage::TrackingIteration, outcome.iterations, ticks);
            let across_gap = lag == 0 && periods > 1;
            tracking.refinable = before.filter(|_| !outcome.held).map(|before| Refinable {
                before,
                periods,
                readings: smoothed,
                pull,
                unanswered: across_gap,
            });
            (outcome, lag, across_gap)
        };
        if outcome.held {
            if partial {
                return GraspEvent::None;
            }
            let since = tracking.since_described;
            return self.held(since);
        }
        tracking.since_described = u16::from(lag);
        if across_gap {
            // Described by the next sample, at lag 1, after the step's
            // second iteration.
            return GraspEvent::None;
        }
        let tracker = &tracking.tracker;
        let state = *tracker.state();
        let angles = crate::grasp::tracking::pitch_yaw_roll_of(&state.orientation);
        let unknown = unknown_joints(set);
        let solved: [f32; 6] = core::array::from_fn(|k| {
            unknown
                .get(k)
                .and_then(|&(f, j)| state.q.get(f).and_then(|q| q.get(j)))
                .copied()
                .unwrap_or(0.0)
        });
        let [s0, s1, s2, s3, s4, s5] = solved.map(|v| to_i16_units(v, CENTIDEG_RAD));
        #[cfg(feature = "recognition")]
        let class = {
            let recognition = meter.start();
            let class = recognise(tracker);
            meter.stop(Stage::Recognition, recognition);
            class
        };
        #[cfg(not(feature = "recognition"))]
        let class = None;
        let frames = PoseFrames {
            class,
            position: ObjectPosition {
                held: false,
                filled_age: 0,
                position_centimm: [state.position.x, state.position.y, state.position.z]
                    .map(|v| to_i16_units(v, CENTIMM)),
            },
            orientation: ObjectOrientation {
                held: false,
                lag,
                angles_centideg: angles.map(|v| to_i16_units(v, CENTIDEG_RAD)),
            },
            joints: [
                SolvedJoints {
                    held: false,
                    unknown: set,
                    half: 0,
                    angles_centideg: [s0, s1, s2],
                },
                SolvedJoints {
                    held: false,
                    unknown: set,
                    half: 1,
                    angles_centideg: [s3, s4, s5],
                },
            ],
        };
        self.last = Some(frames);
        GraspEvent::Pose(frames)
    }

    /// The last good pose, flagged held; its lag is `since`, the periods
    /// since the sample it describes, at most [`POSE_LAG_MAX`].
    fn held(&mut self, since: u16) -> GraspEvent {
        match self.last {
            Some(mut frames) => {
                frames.class = None;
                frames.position.held = true;
                frames.orientation.held = true;
                frames.orientation.lag =
                    u8::try_from(since.min(u16::from(POSE_LAG_MAX))).unwrap_or(POSE_LAG_MAX);
                for j in &mut frames.joints {
                    j.held = true;
                }
                GraspEvent::Pose(frames)
            }
            None => GraspEvent::None,
        }
    }

    /// The guess and the residual at it: the solve starts, its iterations
    /// follow one per sample ([`GraspSession::advance_initial_grasp`]).
    // Not inlined into `sample`: its solver's frame and the tracker's would
    // otherwise be on the stack together.
    #[inline(never)]
    fn start_initial_grasp(
        &mut self,
        command: &GraspCommand,
        mean: [f32; 12],
        noise_variance: f32,
    ) -> GraspResult {
        let Some(shape) = self.shape(command.shape) else {
            return result(GraspOutcome::Refused, 0, 0.0, 0.0);
        };
        let q = as_fingers(mean);
        let fingers = self.config.fingers;
        let nominal = f32::from(command.nominal_centimm) * CENTIMM;
        let Ok(guess) = guess_initial_grasp(&fingers, &q, &shape, nominal) else {
            return result(GraspOutcome::Refused, 0, 0.0, 0.0);
        };
        match InitialGraspSolve::start(&fingers, &q, &shape, &guess, &self.config.initial) {
            Ok(solve) => {
                let residual = solve.residual() as f32;
                self.phase = Phase::Solving(Solving {
                    solve,
                    command: *command,
                    shape,
                    mean,
                    noise_variance,
                });
                result(GraspOutcome::Solving, 0, 0.0, residual)
            }
            Err(_) => result(GraspOutcome::NotConverged, 0, 0.0, f32::INFINITY),
        }
    }

    /// One iteration of the initial grasp; on its end, the tracker starts
    /// from it.
    #[inline(never)]
    fn advance_initial_grasp(&mut self) -> GraspResult {
        let Phase::Solving(solving) = &mut self.phase else {
            return refused();
        };
        let Some(done) = solving
            .solve
            .advance_within(&self.config.initial, INITIAL_GRASP_TRIALS)
        else {
            let (iterations, residual) = (solving.solve.iterations(), solving.solve.residual());
            return result(GraspOutcome::Solving, iterations, 0.0, residual as f32);
        };
        let (command, shape, mean) = (solving.command, solving.shape, solving.mean);
        let bias_test = BiasTest {
            samples: self.config.short_window,
            noise_variance: solving.noise_variance,
            sigmas: self.config.bias_sigmas,
        };
        self.phase = Phase::Idle;
        match done {
            Ok(grasp) => {
                let q = as_fingers(mean);
                let (start, surfaces) = grasp.tracking_start(&shape, q);
                let mut window = WindowFit::new();
                window.hold(as_fingers(mean));
                let mut causal = Smoother::new(AlphaBeta::TRACKING);
                causal.update(mean);
                self.phase = Phase::Tracking(Tracking {
                    tracker: Tracker::new(
                        self.config.fingers,
                        surfaces,
                        unknown_joints(command.unknown),
                        start,
                    ),
                    set: command.unknown,
                    window,
                    bias_test,
                    causal,
                    causal_pending: 0,
                    since_described: u16::from(self.lag),
                    refinable: None,
                });
                let dimension = grasp.shape_unknowns.first().copied().unwrap_or(0.0);
                result(
                    GraspOutcome::Grasped,
                    grasp.report.iterations,
                    dimension,
                    grasp.report.residual as f32,
                )
            }
            Err(crate::solver::SolveError::NonConvergence {
                iterations,
                residual,
            }) => result(GraspOutcome::NotConverged, iterations, 0.0, residual as f32),
            Err(crate::solver::SolveError::NotFinite) => {
                result(GraspOutcome::NotConverged, 0, 0.0, f32::INFINITY)
            }
        }
    }
}

#[cfg(feature = "recognition")]
/// The grasp recognised (seed 004) from the three tracked fingertip
/// contacts: thumb (1), index (2), middle (3), each a fingertip with the
/// object's normal there.
fn recognise(tracker: &Tracker<f32>) -> Option<GraspClassReport> {
    use crate::recognition::{
        Contact, ContactWeb, GraspClass, PowerGrasp, best_configurations, classify,
    };
    let state = tracker.state();
    let (fingers, surfaces) = tracker.geometry();
    let mut contacts = [Contact {
        finger: 0,
        point: nalgebra::Vector3::zeros(),
        normal: nalgebra::Vector3::z(),
        force: None,
        segment: 0,
    }; 3];
    for (i, slot) in contacts.iter_mut().enumerate() {
        let (finger, surface, c, q) = (
            fingers.get(i)?,
            surfaces.get(i)?,
            state.contacts.get(i)?,
            state.q.get(i)?,
        );
        let (point, _) = finger.contact(*q, c.alpha, c.beta);
        let (_, normal_b) = surface.at(c.eta, c.zeta);
        *slot = Contact {
            finger: i as u8 + 1,
            point,
            normal: state.orientation * normal_b,
            force: None,
            segment: 0,
        };
    }
    let web = ContactWeb::new(&contacts).ok()?;
    let (best, _) = best_configurations(web.fingers())?;
    let classification = classify(&web, best.c_eff, 0.0);
    let code = match classification.class {
        GraspClass::Power(PowerGrasp::Cylindrical) => 1,
        GraspClass::Power(PowerGrasp::CoalHammerType1) => 2,
        GraspClass::Power(PowerGrasp::CoalHammerType2) => 3,
        GraspClass::Power(PowerGrasp::Spherical) => 4,
        GraspClass::FingertipCircular => 5,
        GraspClass::FingertipPrismatic => 6,
        GraspClass::LateralPinch => 7,
        GraspClass::Pinch => 8,
    };
    let mut virtual_fingers = 0x0FFFu16;
    for (k, finger) in web.fingers().iter().enumerate() {
        let block = u16::from(best.configuration.block.get(k).copied().unwrap_or(3) & 3);
        let shift = 2 * u32::from(finger.id.min(5));
        virtual_fingers = (virtual_fingers & !(3 << shift)) | (block << shift);
    }
    let c_eff = best.c_eff * 10_000.0 + 0.5;
    Some(GraspClassReport {
        class: code,
        c_eff_e4: if c_eff.is_finite() && c_eff > 0.0 {
            c_eff as u16
        } else {
            0
        },
        virtual_fingers,
        planar: classification.planar,
        volar: web.volar(),
    })
}

/// The answer to a command the controller cannot carry out.
pub const fn refused() -> GraspResult {
    GraspResult::REFUSED
}

fn result(outcome: GraspOutcome, iterations: u32, dimension: f32, residual: f32) -> GraspResult {
    let saturate = |v: f32, unit: f32| {
        let scaled = v / unit + 0.5;
        if scaled.is_nan() || scaled < 0.0 {
            0
        } else {
            scaled as u16
        }
    };
    GraspResult {
        outcome,
        iterations: u8::try_from(iterations).unwrap_or(u8::MAX),
        dimension_centimm: saturate(dimension, CENTIMM),
        residual_um: saturate(residual, 0.001),
    }
}

#[cfg(test)]
mod tests {
    use super::{Capture, NOISE_FLOOR_VARIANCE};
    use crate::wire::GraspCommand;

    /// The capture's sums after `samples`, as the session adds them.
    fn captured(samples: impl Iterator<Item = [f32; 12]>) -> Capture {
        let mut capture = Capture {
            command: GraspCommand::RELEASE,
            sum: [0.0; 12],
            count: 0,
            first: [0.0; 12],
            deviations: [0.0; 12],
            squares: [0.0; 12],
        };
        for angles in samples {
            capture.add(angles);
        }
        capture
    }

    #[test]
    fn the_holds_noise_is_its_sample_variance_without_the_angles_cancellation() {
        // Alternating +-sigma about 1.5 rad on every channel: the sample
        // variance is sigma^2 n / (n - 1), which the squares of whole
        // angles (2.25 against 1.7e-6) would lose in f32.
        let sigma = 1.3e-3f32;
        let n = 40;
        let capture = captured((0..n).map(|k| [1.5 + if k % 2 == 0 { sigma } else { -sigma }; 12]));
        let want = sigma * sigma * n as f32 / (n - 1) as f32;
        let got = capture.noise_variance();
        assert!((got - want).abs() < 0.01 * want, "{got} {want}");
    }

    #[test]
    fn a_still_or_single_sample_has_the_quantisation_floor() {
        assert_eq!(
            captured(core::iter::repeat_n([0.7; 12], 40)).noise_variance(),
            NOISE_FLOOR_VARIANCE
        );
        assert_eq!(
            captured(core::iter::once([0.7; 12])).noise_variance(),
            NOISE_FLOOR_VARIANCE
        );
        assert_eq!(
            captured(core::iter::empty()).noise_variance(),
            NOISE_FLOOR_VARIANCE
        );
        let hostile = captured([[f32::NAN; 12], [1.0; 12]].into_iter());
        assert_eq!(hostile.noise_variance(), NOISE_FLOOR_VARIANCE);
    }
}
