//! The bio-inspired power-grasp planner (seed 001): the posture that
//! minimises the joints' distances from the object (Nelder-Mead over the
//! CMC x-coordinate and the inclination `alpha`), then logarithmic-spiral
//! fingertip paths with DIP = 2/3 PIP.
//!
//! * [`posture`](mod@posture): the hand, the object, the wrap, eq. (1) and its minimum.
//! * [`trajectory`]: the spirals (eq. 8-12), the time law and the inverse
//!   kinematics.
//!
//! A [`GraspPlan`] holds the optimum and one spiral per finger; joint angles
//! at any instant are computed when asked ([`GraspPlan::angles_at`]), so a
//! trajectory costs no storage. The formulation, and where the text is
//! missing and a choice was made, is `docs/planner.md`.

pub mod posture;
pub mod search;
pub mod trajectory;

pub use posture::{
    Closing, Cylinder, FingerPosture, HandPosture, PlannerHand, PostureError, SectionMap,
    finger_posture, objective, optimise, posture,
};
pub use search::{PostureSearch, SearchMethod};
pub use trajectory::{
    Approach, FingerPath, IkError, Spiral, forward_kinematics, inverse_kinematics,
};

use crate::real::Real;
use crate::solver::{NelderMeadOptions, NelderMeadReport};

/// Why no plan was made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanError {
    /// No posture at the optimum (or the search never left infeasible
    /// points).
    Posture(PostureError),
    /// A fingertip's spiral is degenerate (the optimised finger is open).
    Spiral {
        /// Index 0 .. little 3.
        finger: u8,
    },
    /// The object reaches the palm's plane or lies behind it (`z_o <
    /// r_obj`, or not a number): the fingers flex towards `+z`, so no
    /// posture wraps it (the search would wander to the edge of its domain,
    /// alpha at 90 degrees). An object in front of the palm but nearer than
    /// `r_obj + t0` is planned: the hand may shift along `x` to clear it.
    ObjectBehindPalm,
    /// `fminsearch`'s start (`[x mm, alpha degrees]`) has no posture (a
    /// joint of the open hand there is inside the object, or a finger
    /// cannot close clear of it), and no point of the search found one:
    /// start elsewhere, or use the global search.
    InfeasibleStart([f64; 2]),
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            PlanError::Posture(error) => write!(f, "no posture at the optimum: {error}"),
            PlanError::Spiral { finger } => write!(
                f,
                "finger {finger}'s fingertip path is degenerate (the finger is open at the optimum)"
            ),
            PlanError::InfeasibleStart([x, alpha]) => write!(
                f,
                "the search's start (x {x} mm, alpha {alpha} degrees) has no posture (a joint \
                 there is inside the object) and the search found none from it: start \
                 elsewhere, or use the global search"
            ),
            PlanError::ObjectBehindPalm => write!(
                f,
                "the object reaches the palm's plane or lies behind the palm (its axis must be more \
                 than its radius in front of the palm, z > r)"
            ),
        }
    }
}

impl core::error::Error for PlanError {}

/// A planned grasp: the posture and the four fingertip paths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspPlan<T: Real> {
    /// The optimal posture.
    pub posture: HandPosture<T>,
    /// The search.
    pub search: NelderMeadReport<T, 2>,
    /// Index, middle, ring, little.
    pub paths: [FingerPath<T>; 4],
    /// Seconds of closing motion.
    pub duration: T,
}

impl<T: Real> GraspPlan<T> {
    /// Plans a grasp of `object` by `fminsearch` from the search start
    /// `start` (`[x mm, alpha degrees]`), closing in `duration` seconds.
    pub fn new(
        hand: &PlannerHand<T>,
        object: &Cylinder<T>,
        start: [T; 2],
        options: &NelderMeadOptions,
        duration: T,
    ) -> Result<Self, PlanError> {
        Self::searched(
            hand,
            object,
            &SearchMethod::Fminsearch { start },
            options,
            duration,
        )
    }

    /// Plans a grasp of `object` by `method`, closing in `duration`
    /// seconds, streamed every 0.02 s (the controller's profile period).
    pub fn searched(
        hand: &PlannerHand<T>,
        object: &Cylinder<T>,
        method: &SearchMethod<T>,
        options: &NelderMeadOptions,
        duration: T,
    ) -> Result<Self, PlanError> {
        Self::sampled(
            hand,
            object,
            method,
            options,
            duration,
            T::of(PROFILE_PERIOD_S),
        )
    }

    /// The same, streamed every `period` seconds: the instants at which
    /// each finger's spiral is checked ([`PlanJob::sampled_every`]).
    pub fn sampled(
        hand: &PlannerHand<T>,
        object: &Cylinder<T>,
        method: &SearchMethod<T>,
        options: &NelderMeadOptions,
        duration: T,
        period: T,
    ) -> Result<Self, PlanError> {
        // The job driven to its end: one path for the plan computed at once
        // and the plan spread over control periods.
        let mut job =
            PlanJob::with_method(hand, object, method, options, duration).sampled_every(period);
        loop {
            if let Some(plan) = job.advance(usize::MAX) {
                return plan;
            }
        }
    }

    /// The plan of an optimised `posture`: one spiral per finger.
    pub fn from_posture(
        hand: &PlannerHand<T>,
        posture: HandPosture<T>,
        search: NelderMeadReport<T, 2>,
        duration: T,
    ) -> Result<Self, PlanError> {
        let mut paths = [None; 4];
        for (finger, (slot, p)) in paths.iter_mut().zip(posture.fingers.iter()).enumerate() {
            *slot = Some(
                FingerPath::new(
                    hand.links,
                    [hand.mcp_extension, hand.mcp_limit, hand.pip_limit],
                    p.angles,
                )
                .ok_or(PlanError::Spiral {
                    finger: finger as u8,
                })?
                .with_approach(Approach::Closing(p.closing))
                .from_mcp(-hand.mcp_extension.max(T::zero())),
            );
        }
        let [Some(p0), Some(p1), Some(p2), Some(p3)] = paths else {
            return Err(PlanError::Spiral { finger: 0 });
        };
        Ok(GraspPlan {
            posture,
            search,
            paths: [p0, p1, p2, p3],
            duration,
        })
    }

    /// Every finger's joint angles `t` seconds into the motion (clamped).
    pub fn angles_at(&self, t: T) -> Result<[[T; 3]; 4], IkError> {
        let mut out = [[T::zero(); 3]; 4];
        for (slot, path) in out.iter_mut().zip(self.paths.iter()) {
            *slot = path.at(t, self.duration)?;
        }
        Ok(out)
    }
}

/// The objective evaluation a [`PlanJob`] is part-way through.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Evaluation<T: Real> {
    point: [T; 2],
    map: Option<SectionMap<T>>,
    fingers: [FingerPosture<T>; 4],
    next_finger: usize,
    sum: T,
}

/// A grasp plan computed a little at a time, so that a control loop keeps
/// its rate while it plans: [`PlanJob::advance`] wraps at most the given
/// number of fingers (the unit of work: one finger's share of eq. (1),
/// [`finger_posture`]) and returns the plan once the search and the spirals
/// are done. The search, its evaluations and the plan are exactly
/// [`GraspPlan::new`]'s; only the work is spread out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanJob<T: Real> {
    hand: PlannerHand<T>,
    object: Cylinder<T>,
    duration: T,
    search: PostureSearch<T>,
    evaluation: Option<Evaluation<T>>,
    /// The best complete posture seen, and its point: the search's optimum
    /// at the end (a point better than every vertex always joins the
    /// simplex, and leaves it only for a better one).
    best: Option<([T; 2], HandPosture<T>)>,
    fingers_wrapped: u32,
    /// Units of work done: finger wraps and spiral checks.
    units: u32,
    /// `fminsearch`'s start, until its evaluation finds a posture there.
    start: Option<[T; 2]>,
    /// `fminsearch`'s start had no posture.
    start_infeasible: bool,
    /// The stream's sample period, seconds: the instants at which the
    /// seed's spirals are checked.
    period: T,
    /// The plan once the search is done, its spirals being checked.
    checking: Option<SpiralCheck<T>>,
}

/// The check of each finger's spiral at the stream's instants, a few
/// samples a unit of work.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SpiralCheck<T: Real> {
    plan: GraspPlan<T>,
    finger: usize,
    sample: u32,
    clear: [bool; 4],
}

/// Spiral samples checked per unit of work (a finger wrap's worth, about
/// 36 000 instructions on the M4F: an inverse kinematics and a capsule
/// test each).
pub const SPIRAL_SAMPLES_PER_UNIT: u32 = 4;

/// The controller's profile period, seconds: the default instants of the
/// spirals' check.
const PROFILE_PERIOD_S: f64 = 0.02;

impl<T: Real> PlanJob<T> {
    /// A plan of `object` by `fminsearch` from `start` (`[x mm, alpha
    /// degrees]`), closing in `duration` seconds; no work is done yet.
    pub fn new(
        hand: &PlannerHand<T>,
        object: &Cylinder<T>,
        start: [T; 2],
        options: &NelderMeadOptions,
        duration: T,
    ) -> Self {
        Self::with_method(
            hand,
            object,
            &SearchMethod::Fminsearch { start },
            options,
            duration,
        )
    }

    /// A plan of `object` by `method`, closing in `duration` seconds; no
    /// work is done yet.
    pub fn with_method(
        hand: &PlannerHand<T>,
        object: &Cylinder<T>,
        method: &SearchMethod<T>,
        options: &NelderMeadOptions,
        duration: T,
    ) -> Self {
        PlanJob {
            hand: *hand,
            object: *object,
            duration,
            search: PostureSearch::new(hand, object, method, options),
            evaluation: None,
            best: None,
            fingers_wrapped: 0,
            units: 0,
            start: match method {
                SearchMethod::Fminsearch { start } => Some(*start),
                SearchMethod::Global { .. } => None,
            },
            start_infeasible: false,
            period: T::of(PROFILE_PERIOD_S),
            checking: None,
        }
    }

    /// The same job with the stream sampled every `period` seconds (0.02,
    /// the controller's profile period, unless set): the seed's spiral is
    /// followed where every sample of it is clear of the object.
    pub fn sampled_every(self, period: T) -> Self {
        PlanJob { period, ..self }
    }

    /// Objective evaluations so far.
    pub fn evaluations(&self) -> u32 {
        self.search.evaluations()
    }

    /// Fingers wrapped so far (four per evaluation, fewer where a finger
    /// penetrates and the rest are skipped).
    pub fn fingers_wrapped(&self) -> u32 {
        self.fingers_wrapped
    }

    /// Units of work done so far ([`PlanJob::advance`]): the finger
    /// wraps, then the spirals' checks.
    pub fn units(&self) -> u32 {
        self.units
    }

    /// The best complete posture evaluated so far, if any: what a stream
    /// may follow while the search goes on (the optimum's at the end).
    pub fn best_posture(&self) -> Option<&HandPosture<T>> {
        self.best.as_ref().map(|(_, posture)| posture)
    }

    /// The plan's closing time, seconds.
    pub fn duration(&self) -> T {
        self.duration
    }

    /// Does at most `fingers` units of work (at least one): a finger wrap
    /// of the search, or, once it is done, [`SPIRAL_SAMPLES_PER_UNIT`]
    /// samples of the spirals' check; `Some` once the plan is finished.
    pub fn advance(&mut self, fingers: usize) -> Option<Result<GraspPlan<T>, PlanError>> {
        let in_front = self.object.z > self.object.radius;
        if !in_front {
            return Some(Err(PlanError::ObjectBehindPalm));
        }
        let radians = T::of(core::f64::consts::PI / 180.0);
        let mut done = 0;
        while done < fingers.max(1) {
            if let Some(check) = self.checking.as_mut() {
                done += 1;
                self.units = self.units.saturating_add(1);
                if check_spirals(check, &self.hand, &self.object, self.period) {
                    return Some(Ok(finish_check(check)));
                }
                continue;
            }
            let Some(point) = self.search.point() else {
                match self.finish() {
                    Ok(plan) => {
                        self.checking = Some(SpiralCheck {
                            plan,
                            finger: 0,
                            sample: 0,
                            clear: [true; 4],
                        });
                        continue;
                    }
                    Err(error) => return Some(Err(error)),
                }
            };
            let mut evaluation = self.evaluation.take().unwrap_or_else(|| {
                let [x, alpha_deg] = point;
                let blank = FingerPosture {
                    angles: [T::zero(); 3],
                    distances: [T::zero(); 4],
                    mcp: [T::zero(); 3],
                    closing: Closing::ProximalFirst,
                };
                Evaluation {
                    point,
                    map: (x.is_finite() && alpha_deg.is_finite())
                        .then(|| SectionMap::new(&self.object, alpha_deg * radians))
                        .flatten(),
                    fingers: [blank; 4],
                    next_finger: 0,
                    sum: T::zero(),
                }
            });
            let [x, alpha_deg] = evaluation.point;
            let alpha = alpha_deg * radians;
            let wrapped = evaluation.map.as_ref().map(|map| {
                finger_posture(
                    &self.hand,
                    &self.object,
                    map,
                    x,
                    alpha,
                    evaluation.next_finger,
                )
            });
            self.fingers_wrapped = self.fingers_wrapped.saturating_add(1);
            self.units = self.units.saturating_add(1);
            done += 1;
            match wrapped {
                Some(Ok((posture, share))) => {
                    if let Some(slot) = evaluation.fingers.get_mut(evaluation.next_finger) {
                        *slot = posture;
                    }
                    evaluation.sum += share;
                    evaluation.next_finger += 1;
                    if evaluation.next_finger < evaluation.fingers.len() {
                        self.evaluation = Some(evaluation);
                        continue;
                    }
                    let value = evaluation.sum;
                    if value.is_finite()
                        && self.best.as_ref().is_none_or(|(_, b)| value < b.objective)
                    {
                        self.best = Some((
                            evaluation.point,
                            HandPosture {
                                x,
                                alpha,
                                fingers: evaluation.fingers,
                                objective: value,
                            },
                        ));
                    }
                    self.search.tell(value);
                }
                // No posture here: the search rejects the point.
                _ => {
                    if self.start == Some(evaluation.point) && self.search.evaluations() == 0 {
                        self.start_infeasible = true;
                    }
                    self.search.tell(T::one() / T::zero())
                }
            }
        }
        None
    }

    fn finish(&self) -> Result<GraspPlan<T>, PlanError> {
        let report = match self.search.report() {
            Some(Ok(report)) => report,
            _ => {
                return Err(match self.start {
                    Some([x, alpha]) if self.start_infeasible && self.best.is_none() => {
                        PlanError::InfeasibleStart([x.to_f64(), alpha.to_f64()])
                    }
                    _ => PlanError::Posture(PostureError::NotFinite),
                });
            }
        };
        let posture = match &self.best {
            Some((point, posture)) if *point == report.x => *posture,
            _ => {
                let radians = T::of(core::f64::consts::PI / 180.0);
                let [x, alpha_deg] = report.x;
                posture(&self.hand, &self.object, x, alpha_deg * radians)
                    .map_err(PlanError::Posture)?
            }
        };
        GraspPlan::from_posture(&self.hand, posture, report, self.duration)
    }
}

/// Checks up to [`SPIRAL_SAMPLES_PER_UNIT`] samples of the spirals; true
/// when every finger's are checked. A spiral sample is clear when the
/// inverse kinematics reaches it and every phalanx is outside its
/// clearance ([`posture::phalanx_clearance`]); the samples are the
/// stream's, `k period` for `k` from 0 to the first at or after the end.
fn check_spirals<T: Real>(
    check: &mut SpiralCheck<T>,
    hand: &PlannerHand<T>,
    object: &Cylinder<T>,
    period: T,
) -> bool {
    let plan = &check.plan;
    let Some(map) = SectionMap::new(object, plan.posture.alpha) else {
        check.clear = [false; 4];
        return true;
    };
    let ticks = plan.duration / period;
    let last = if period > T::zero() && ticks.is_finite() {
        let whole = ticks.to_u32_saturating();
        whole.saturating_add(u32::from(T::of(f64::from(whole)) < ticks))
    } else {
        0
    };
    for _ in 0..SPIRAL_SAMPLES_PER_UNIT {
        let (Some(finger), Some(path)) = (
            plan.posture.fingers.get(check.finger),
            plan.paths.get(check.finger),
        ) else {
            return true;
        };
        let section = map.finger(object, finger.mcp);
        let spiral = path.with_approach(Approach::Spiral);
        let t = T::of(f64::from(check.sample)) * period;
        let clear = spiral.at(t, plan.duration).is_ok_and(|angles| {
            let (clearance, slack) =
                posture::phalanx_clearance(&section, hand, object.radius, angles);
            clearance >= -slack
        });
        if let Some(slot) = check.clear.get_mut(check.finger) {
            *slot &= clear;
        }
        if !clear || check.sample >= last {
            check.finger += 1;
            check.sample = 0;
        } else {
            check.sample += 1;
        }
        if check.finger >= check.clear.len() {
            return true;
        }
    }
    false
}

/// The checked plan: each finger on its spiral where every sample of it
/// was clear, on its certified closing elsewhere.
fn finish_check<T: Real>(check: &SpiralCheck<T>) -> GraspPlan<T> {
    let mut plan = check.plan;
    for ((path, finger), clear) in plan
        .paths
        .iter_mut()
        .zip(plan.posture.fingers.iter())
        .zip(check.clear)
    {
        *path = path.with_approach(if clear {
            Approach::Spiral
        } else {
            Approach::Closing(finger.closing)
        });
    }
    plan
}
