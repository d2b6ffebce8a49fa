//! How the posture's optimum is searched: `fminsearch` from a given start
//! (the seed's method, kept to compare with MATLAB and scipy), or a global
//! search that a jump of the objective cannot trap.
//!
//! **Why a global stage.** Eq. (1) is not continuous: where a finger
//! switches between wrapping the object and stopping short of it, its share
//! jumps by millimetres, and where a joint would start inside the object
//! there is no posture at all. Nelder-Mead from one start stops at the
//! first jump that walls it in and reports convergence; from the seed's
//! start half of the plans over radii 15-50 mm and gaps of 10-80 mm to the
//! palm end above their global minimum, many with no posture at the start.
//!
//! **The global search.** The optimal hand is aligned with the object's
//! section (`alpha` within a tenth of a degree of the inclination `beta`
//! on every plan of the tests), so the global stage scans `x` alone at
//! `alpha = beta`: `scan_points` points over the reach of the fingers,
//! `x` from `x_c - w` to `x_c + w`, where `x_c = x_o - a0 / cos(beta)`
//! puts the middle of the MCP row over the axis and
//! `w = r_obj + a1 + a2 + a3`. The scan's lowest local minima (at most
//! [`MAX_STARTS`], the `starts` best) each start a Nelder-Mead search in
//! `(x, alpha)` whose initial simplex steps `x` by the scan's spacing and
//! `alpha` by [`ALPHA_STEP_DEG`]; the best of their results is the optimum.
//! Each local search has the options' budget; the report counts every
//! evaluation, the scan's included.
//!
//! Cost: `scan_points + starts x` (a local search's evaluations), each
//! evaluation four fingers' wraps.

use crate::real::Real;
use crate::solver::{NelderMead, NelderMeadError, NelderMeadOptions, NelderMeadReport};

use super::posture::{Cylinder, PlannerHand};

/// Most local searches a global search starts.
pub const MAX_STARTS: usize = 4;

/// The global search's scan points by default.
pub const SCAN_POINTS: u16 = 32;

/// The global search's local searches by default.
pub const STARTS: u8 = 2;

/// The step of `alpha` in a local search's initial simplex, degrees.
pub const ALPHA_STEP_DEG: f64 = 2.0;

/// How the posture is searched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SearchMethod<T> {
    /// `fminsearch` from `start` (`[x mm, alpha degrees]`), its initial
    /// simplex by its own rule: the seed's method.
    Fminsearch {
        /// The start.
        start: [T; 2],
    },
    /// A scan of `x` at `alpha = beta`, then Nelder-Mead from the scan's
    /// best local minima (the module's documentation).
    Global {
        /// Points of the scan (at least 3).
        scan_points: u16,
        /// Local searches (1 to [`MAX_STARTS`]).
        starts: u8,
    },
}

impl<T: Real> SearchMethod<T> {
    /// The global search with [`SCAN_POINTS`] scan points and [`STARTS`]
    /// local searches.
    pub const fn global() -> Self {
        SearchMethod::Global {
            scan_points: SCAN_POINTS,
            starts: STARTS,
        }
    }
}

/// Where the search stands.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Stage<T: Real> {
    /// Scan point `index` is asked for.
    Scan { index: u16 },
    /// Local search `start` (an index into the candidates) runs.
    Local {
        start: usize,
        search: NelderMead<T, 2, 3>,
    },
    /// Finished.
    Done,
}

/// A posture search that asks for one point at a time, like
/// [`NelderMead`]: [`PostureSearch::point`] is the `[x mm, alpha degrees]`
/// whose objective it needs, [`PostureSearch::tell`] takes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PostureSearch<T: Real> {
    options: NelderMeadOptions,
    stage: Stage<T>,
    /// The scan: first point, spacing, points, `alpha` (degrees).
    scan: (T, T, u16, T),
    starts: usize,
    /// The scan's last two values, for its local minima.
    previous: [T; 2],
    /// The best local minima of the scan so far, `(value, x)`, best first.
    candidates: [(T, T); MAX_STARTS],
    /// How many candidates there are.
    found: usize,
    /// Evaluations of the finished stages.
    spent: u32,
    /// The best local search's report so far.
    best: Option<NelderMeadReport<T, 2>>,
    /// Why the first local search could not start, if none could.
    failure: Option<NelderMeadError>,
}

impl<T: Real> PostureSearch<T> {
    /// A search of `object`'s posture for `hand` by `method`.
    pub fn new(
        hand: &PlannerHand<T>,
        object: &Cylinder<T>,
        method: &SearchMethod<T>,
        options: &NelderMeadOptions,
    ) -> Self {
        let infinity = T::one() / T::zero();
        let mut search = PostureSearch {
            options: *options,
            stage: Stage::Done,
            scan: (T::zero(), T::zero(), 0, T::zero()),
            starts: 0,
            previous: [infinity; 2],
            candidates: [(infinity, T::zero()); MAX_STARTS],
            found: 0,
            spent: 0,
            best: None,
            failure: None,
        };
        match *method {
            SearchMethod::Fminsearch { start } => {
                search.stage = Stage::Local {
                    start: 0,
                    search: NelderMead::new(start, options),
                };
                search.starts = 1;
            }
            SearchMethod::Global {
                scan_points,
                starts,
            } => {
                let points = scan_points.max(3);
                let [a1, a2, a3] = hand.links;
                let reach = object.radius + a1 + a2 + a3;
                let centre = object.x - hand.palm / object.inclination.cosine();
                let spacing = reach * T::of(2.0) / T::of(f64::from(points - 1));
                let alpha = object.inclination * T::of(180.0 / core::f64::consts::PI);
                search.scan = (centre - reach, spacing, points, alpha);
                search.starts = usize::from(starts).clamp(1, MAX_STARTS);
                search.stage = Stage::Scan { index: 0 };
            }
        }
        search
    }

    fn scan_point(&self, index: u16) -> [T; 2] {
        let (first, spacing, _, alpha) = self.scan;
        [first + spacing * T::of(f64::from(index)), alpha]
    }

    /// The point whose value the search needs next; `None` once finished.
    pub fn point(&self) -> Option<[T; 2]> {
        match &self.stage {
            Stage::Scan { index } => Some(self.scan_point(*index)),
            Stage::Local { search, .. } => search.point(),
            Stage::Done => None,
        }
    }

    /// Evaluations so far.
    pub fn evaluations(&self) -> u32 {
        match &self.stage {
            Stage::Local { search, .. } => self.spent.saturating_add(search.evaluations()),
            _ => self.spent,
        }
    }

    /// Keeps `(value, x)` among the best `starts` candidates, best first.
    fn candidate(&mut self, value: T, x: T) {
        if !value.is_finite() {
            return;
        }
        let kept = self.found;
        let slot = (0..kept)
            .find(|&k| self.candidates.get(k).is_some_and(|c| value < c.0))
            .unwrap_or(kept);
        if slot >= self.starts {
            return;
        }
        // The worse ones move down a place; the last of a full list drops.
        let mut k = kept.min(self.starts - 1);
        while k > slot {
            if let Some(&moved) = self.candidates.get(k - 1)
                && let Some(to) = self.candidates.get_mut(k)
            {
                *to = moved;
            }
            k -= 1;
        }
        if let Some(to) = self.candidates.get_mut(slot) {
            *to = (value, x);
        }
        self.found = (kept + 1).min(self.starts);
    }

    /// Starts local search `start`, or finishes when there is none.
    fn start_local(&mut self, start: usize) {
        self.stage = match self.candidates.get(start) {
            Some(&(value, x)) if start < self.found && value.is_finite() => {
                let (_, spacing, _, alpha) = self.scan;
                Stage::Local {
                    start,
                    search: NelderMead::with_steps(
                        [x, alpha],
                        [spacing, T::of(ALPHA_STEP_DEG)],
                        &self.options,
                    ),
                }
            }
            _ => Stage::Done,
        };
    }

    /// The value at [`PostureSearch::point`]; a non-finite value counts as
    /// `+infinity`. Ignored once finished.
    pub fn tell(&mut self, value: T) {
        let infinity = T::one() / T::zero();
        let value = if value.is_finite() { value } else { infinity };
        match &mut self.stage {
            Stage::Scan { index } => {
                let index = *index;
                let (_, _, points, _) = self.scan;
                self.spent = self.spent.saturating_add(1);
                // The previous point is a local minimum when it is no
                // higher than both of its neighbours (the ends count).
                let [before, at] = self.previous;
                if index > 0 && at <= before && at < value {
                    let [x, _] = self.scan_point(index - 1);
                    self.candidate(at, x);
                }
                self.previous = [at, value];
                if index + 1 < points {
                    self.stage = Stage::Scan { index: index + 1 };
                } else {
                    if value <= at {
                        let [x, _] = self.scan_point(index);
                        self.candidate(value, x);
                    }
                    self.start_local(0);
                }
            }
            Stage::Local { start, search } => {
                search.tell(value);
                if search.point().is_some() {
                    return;
                }
                let start = *start;
                let evaluations = search.evaluations();
                match search.report() {
                    Some(Ok(report)) if self.best.is_none_or(|b| report.f < b.f) => {
                        self.best = Some(report);
                    }
                    Some(Err(error)) => {
                        self.failure.get_or_insert(error);
                    }
                    _ => {}
                }
                self.spent = self.spent.saturating_add(evaluations);
                self.start_local(start + 1);
            }
            Stage::Done => {}
        }
    }

    /// The outcome once finished: the best local search's optimum, with
    /// every evaluation of the search counted.
    pub fn report(&self) -> Option<Result<NelderMeadReport<T, 2>, NelderMeadError>> {
        if self.stage != Stage::Done {
            return None;
        }
        Some(match self.best {
            Some(report) => Ok(NelderMeadReport {
                evaluations: self.spent,
                stop: report.stop,
                ..report
            }),
            None => Err(self.failure.unwrap_or(NelderMeadError::NotFiniteAtStart)),
        })
    }
}
