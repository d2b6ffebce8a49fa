//! The offline floor of grasp tracking: what an estimator that sees the
//! whole recorded run at once gets from the same readings.
//!
//! Every tracked sample `k` has 30 unknowns: the object's position (3) and
//! orientation (3, a rotation applied on the right of the current
//! estimate), the contact coordinates `(alpha, beta, eta, zeta)` of the
//! three fingers (12) and all twelve joints of thumb, index and middle
//! (12). Sample `k`'s residuals tie it to sample `k - 1`: the tracker's own
//! seven equations per finger ((1'), (2'), (3'),
//! [`handctl_core::grasp::tracking::finger_residuals`], with `delta theta`
//! the rotation from `k - 1` to `k`), each divided by
//! [`BatchOptions::constraint_sigma_mm`], and the twelve readings, each
//! joint's difference from its reading divided by
//! [`BatchOptions::reading_sigma_rad`]. A [`MotionPrior`] adds, at every
//! sample, the second differences of position, orientation and joints,
//! each divided by its deviation. The first state is given (the same start
//! the online tracker gets). The sum of squares over every sample is
//! minimised at once by Levenberg-Marquardt; a group of rows spans at most
//! three consecutive samples, so the normal equations are banded (half
//! bandwidth 89) and a banded Cholesky solves them in `30 N * 90^2`
//! operations rather than `(30 N)^3 / 3`.
//!
//! Without the prior this is the maximum-likelihood estimate of each
//! sample from the readings and the exact constraints; with it, the
//! estimate of a smooth motion from the whole run, which no causal
//! estimator with the same models and readings beats on average: the
//! ratio of the online tracker's error to it is the tracker's figure of
//! merit (docs/validation.md, "The offline floor").
//!
//! Host only, `f64`, `Vec`: a run of 150 samples is a 4 500-unknown
//! problem, solved in about four iterations of 20 000 residual evaluations
//! each (the Jacobian by central differences), under a second.

use super::run::{
    CALIBRATION_NOISE_STREAM, CALIBRATION_SAMPLES, Sensors, channel_angles, jig_angles_deg,
    rotation_error_deg,
};
use super::truth::{Truth, ground_truth};
use crate::exoskeleton::operator::SplitMix64;
use crate::files::grasp::GraspScenario;
use handctl_core::acquisition::{CaptureDone, Jig, TwoPoseCalibrator};
use handctl_core::controller::{GraspConfig, GraspEvent, GraspSession};
use handctl_core::cost::Meter;
use handctl_core::grasp::ObjectShape;
use handctl_core::grasp::tracking::{
    Contact, Surface, TrackState, finger_residuals, orthonormalise, rotation,
};
use handctl_core::kinematics::FingerGeometry;
use handctl_core::wire::CHANNELS;
use handctl_core::wire::{
    GraspAction, GraspBox, GraspCommand, GraspHeights, GraspShape, UnknownSet,
};
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, SVector, Vector3};

/// Unknowns of one sample.
pub const STATE: usize = 30;
/// Residuals of one sample: 3 x 7 constraints and 12 readings.
const ROWS: usize = 33;

type Column = SVector<f64, STATE>;

/// The weights and the solver's limits.
#[derive(Clone, Copy, Debug)]
pub struct BatchOptions {
    /// The deviation allowed to the constraint equations (mm): small, so
    /// that they hold nearly exactly (the linearised rolling (A3) has a
    /// second-order error of about 1e-3 mm a step).
    pub constraint_sigma_mm: f64,
    /// The deviation of a reading (radians).
    pub reading_sigma_rad: f64,
    /// Levenberg-Marquardt iterations at most.
    pub max_iterations: usize,
    /// Stop when the cost falls by less than this fraction.
    pub relative_tolerance: f64,
}

impl Default for BatchOptions {
    /// 1 um for the constraints, one LSB (300 degrees over 4096 counts) for
    /// the readings.
    fn default() -> Self {
        BatchOptions {
            constraint_sigma_mm: 1e-3,
            reading_sigma_rad: (300.0f64 / 4096.0).to_radians(),
            max_iterations: 30,
            relative_tolerance: 1e-9,
        }
    }
}

/// The problem: the hand, the object's surfaces and the weights.
#[derive(Clone, Copy, Debug)]
pub struct Batch<'a> {
    /// Thumb, index and middle.
    pub fingers: &'a [FingerGeometry<f64>; 3],
    /// The surface under each fingertip.
    pub surfaces: &'a [Surface<f64>; 3],
    /// Weights and limits.
    pub options: BatchOptions,
    /// The motion prior, if any.
    pub prior: Option<MotionPrior>,
    /// The state before the start, for the prior's first second
    /// difference (a window of a longer run).
    pub before_start: Option<TrackState<f64>>,
}

/// How the solve went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatchReport {
    /// Iterations taken.
    pub iterations: usize,
    /// Half the sum of squares at the start.
    pub initial_cost: f64,
    /// At the end.
    pub cost: f64,
}

/// `state` moved by `dx`: position and contacts and joints added, the
/// orientation turned by the rotation of `dx[3..6]` (object frame).
pub fn moved(state: &TrackState<f64>, dx: &Column) -> TrackState<f64> {
    let mut next = *state;
    next.position += Vector3::new(dx[0], dx[1], dx[2]);
    next.orientation =
        orthonormalise(&(state.orientation * rotation(Vector3::new(dx[3], dx[4], dx[5]))));
    for (i, c) in next.contacts.iter_mut().enumerate() {
        c.alpha += dx[6 + 4 * i];
        c.beta += dx[7 + 4 * i];
        c.eta += dx[8 + 4 * i];
        c.zeta += dx[9 + 4 * i];
    }
    for (i, q) in next.q.iter_mut().enumerate() {
        for (j, v) in q.iter_mut().enumerate() {
            *v += dx[18 + 4 * i + j];
        }
    }
    next
}

/// The rotation vector of `m` (orthonormal): `rotation(log(m)) = m`,
/// accurate to rounding for small angles (the angle from `atan2` of the
/// skew part's length and the trace, not `acos` of the trace).
pub fn rotation_log(m: &Matrix3<f64>) -> Vector3<f64> {
    let axial = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) / 2.0;
    let sine = axial.norm();
    let cosine = (m.trace() - 1.0) / 2.0;
    let angle = sine.atan2(cosine);
    if angle > core::f64::consts::PI - 1e-6 {
        // Near a half turn the skew part vanishes: the general method.
        return Rotation3::from_matrix_unchecked(*m).scaled_axis();
    }
    // angle / sin(angle), 1 + angle^2 / 6 below 1e-4.
    let scale = if angle < 1e-4 {
        1.0 + angle * angle / 6.0
    } else {
        angle / sine
    };
    axial * scale
}

/// The motion prior's deviations: how far a sample's second difference
/// (`x[k+1] - 2 x[k] + x[k-1]`) may be from zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionPrior {
    /// Position, mm per sample squared.
    pub position_mm: f64,
    /// Orientation, rad per sample squared.
    pub orientation_rad: f64,
    /// Each joint, rad per sample squared.
    pub joint_rad: f64,
}

/// Residual rows of one prior term: pose (6) and joints (12).
const PRIOR_ROWS: usize = 18;

impl Batch<'_> {
    /// Sample `now`'s residuals, following `previous`, with `reading` its
    /// twelve joints' readings.
    fn residuals(
        &self,
        previous: &TrackState<f64>,
        now: &TrackState<f64>,
        reading: &[[f64; 4]; 3],
    ) -> SVector<f64, ROWS> {
        let mut r = SVector::<f64, ROWS>::zeros();
        let delta_theta = rotation_log(&(previous.orientation.transpose() * now.orientation));
        let c = 1.0 / self.options.constraint_sigma_mm;
        for i in 0..3 {
            let rows = finger_residuals(
                &self.fingers[i],
                &self.surfaces[i],
                previous,
                i,
                now.position,
                delta_theta,
                now.contacts[i],
                now.q[i],
            );
            for (k, v) in rows.into_iter().enumerate() {
                r[7 * i + k] = c * v;
            }
        }
        let w = 1.0 / self.options.reading_sigma_rad;
        for i in 0..3 {
            for j in 0..4 {
                r[21 + 4 * i + j] = w * (now.q[i][j] - reading[i][j]);
            }
        }
        r
    }

    /// The prior's residuals of the second difference at `now`.
    fn prior_residuals(
        prior: &MotionPrior,
        before: &TrackState<f64>,
        now: &TrackState<f64>,
        after: &TrackState<f64>,
    ) -> SVector<f64, PRIOR_ROWS> {
        let mut r = SVector::<f64, PRIOR_ROWS>::zeros();
        let dp = (after.position - 2.0 * now.position + before.position) / prior.position_mm;
        let turn_in = rotation_log(&(before.orientation.transpose() * now.orientation));
        let turn_out = rotation_log(&(now.orientation.transpose() * after.orientation));
        let dt = (turn_out - turn_in) / prior.orientation_rad;
        for k in 0..3 {
            r[k] = dp[k];
            r[3 + k] = dt[k];
        }
        for i in 0..3 {
            for j in 0..4 {
                r[6 + 4 * i + j] =
                    (after.q[i][j] - 2.0 * now.q[i][j] + before.q[i][j]) / prior.joint_rad;
            }
        }
        r
    }

    /// Half the sum of squares of every sample's residuals.
    pub fn cost(
        &self,
        start: &TrackState<f64>,
        states: &[TrackState<f64>],
        readings: &[[[f64; 4]; 3]],
    ) -> f64 {
        let sum: f64 = self
            .groups(states.len())
            .into_iter()
            .map(|(group, _, _)| self.group(start, states, readings, group).norm_squared())
            .sum();
        sum / 2.0
    }

    /// Every group of rows of `n` samples, with the first and last sample
    /// it depends on (the start is not an unknown).
    fn groups(&self, n: usize) -> Vec<(Group, usize, usize)> {
        let mut groups = Vec::with_capacity(2 * n + 1);
        if self.prior.is_some() && self.before_start.is_some() && n > 0 {
            groups.push((Group::PriorAtStart, 0, 0));
        }
        for k in 0..n {
            // Sample k: states k - 1 (or the start) and k.
            groups.push((Group::Sample(k), k.saturating_sub(1), k));
            if self.prior.is_some() && k + 1 < n {
                groups.push((Group::Prior(k), k.saturating_sub(1), k + 1));
            }
        }
        groups
    }

    /// The residuals of one group of rows.
    fn group(
        &self,
        start: &TrackState<f64>,
        states: &[TrackState<f64>],
        readings: &[[[f64; 4]; 3]],
        group: Group,
    ) -> DVector<f64> {
        let at = |i: usize| if i == 0 { start } else { &states[i - 1] };
        match group {
            // Sample k's state is states[k], at(k + 1); its previous at(k).
            Group::Sample(k) => DVector::from_column_slice(
                self.residuals(at(k), at(k + 1), &readings[k]).as_slice(),
            ),
            Group::Prior(k) => match &self.prior {
                Some(prior) => DVector::from_column_slice(
                    Self::prior_residuals(prior, at(k), at(k + 1), at(k + 2)).as_slice(),
                ),
                None => DVector::zeros(0),
            },
            Group::PriorAtStart => match (&self.prior, &self.before_start, states.first()) {
                (Some(prior), Some(before), Some(first)) => DVector::from_column_slice(
                    Self::prior_residuals(prior, before, start, first).as_slice(),
                ),
                _ => DVector::zeros(0),
            },
        }
    }

    /// The estimate of every sample after `start` from `readings` (one per
    /// sample), starting the search from `guess` (one state per sample,
    /// e.g. the online tracker's). Returns the states and the report.
    pub fn solve(
        &self,
        start: &TrackState<f64>,
        readings: &[[[f64; 4]; 3]],
        guess: &[TrackState<f64>],
    ) -> (Vec<TrackState<f64>>, BatchReport) {
        let n = readings.len().min(guess.len());
        let readings = &readings[..n];
        let mut states: Vec<TrackState<f64>> = guess[..n].to_vec();
        let mut cost = self.cost(start, &states, readings);
        let initial_cost = cost;
        let mut lambda = 1e-6;
        let mut iterations = 0;
        while iterations < self.options.max_iterations && n > 0 {
            iterations += 1;
            let (band, gradient) = self.normal_equations(start, &states, readings);
            let mut improved = false;
            for _ in 0..10 {
                let Some(step) = band.solve_damped(&gradient, lambda) else {
                    lambda *= 10.0;
                    continue;
                };
                let candidate: Vec<TrackState<f64>> = states
                    .iter()
                    .enumerate()
                    .map(|(k, s)| {
                        let d = Column::from_fn(|p, _| -step[STATE * k + p]);
                        moved(s, &d)
                    })
                    .collect();
                let next = self.cost(start, &candidate, readings);
                if next.is_finite() && next < cost {
                    let gain = (cost - next) / cost.max(f64::MIN_POSITIVE);
                    states = candidate;
                    cost = next;
                    lambda = (lambda / 10.0).max(1e-12);
                    improved = gain > self.options.relative_tolerance;
                    break;
                }
                lambda *= 10.0;
            }
            if !improved {
                break;
            }
        }
        (
            states,
            BatchReport {
                iterations,
                initial_cost,
                cost,
            },
        )
    }

    /// `J^T J` (banded: a group of rows spans at most three consecutive
    /// samples) and `J^T r`, the Jacobian by central differences.
    fn normal_equations(
        &self,
        start: &TrackState<f64>,
        states: &[TrackState<f64>],
        readings: &[[[f64; 4]; 3]],
    ) -> (Band, DVector<f64>) {
        let n = states.len();
        let mut band = Band::zeros(STATE * n, 3 * STATE - 1);
        let mut gradient = DVector::zeros(STATE * n);
        let h = 1e-6;
        let groups = self.groups(n);
        let mut work = states.to_vec();
        for (group, first, last) in groups {
            let r = self.group(start, &work, readings, group);
            let columns = STATE * (last - first + 1);
            let mut jacobian = DMatrix::<f64>::zeros(r.len(), columns);
            for s in first..=last {
                for p in 0..STATE {
                    let mut e = Column::zeros();
                    e[p] = h;
                    let original = work[s];
                    work[s] = moved(&original, &e);
                    let plus = self.group(start, &work, readings, group);
                    work[s] = moved(&original, &-e);
                    let minus = self.group(start, &work, readings, group);
                    work[s] = original;
                    jacobian.set_column(STATE * (s - first) + p, &((plus - minus) / (2.0 * h)));
                }
            }
            let offset = STATE * first;
            let jtr = jacobian.transpose() * &r;
            for (c, v) in jtr.iter().enumerate() {
                gradient[offset + c] += v;
            }
            let jtj = jacobian.transpose() * &jacobian;
            for a in 0..columns {
                for b in 0..=a {
                    band.add(offset + a, offset + b, jtj[(a, b)]);
                }
            }
        }
        (band, gradient)
    }
}

/// A group of residual rows.
#[derive(Clone, Copy, Debug)]
enum Group {
    /// Sample `k`'s constraints and readings.
    Sample(usize),
    /// The motion prior at sample `k + 1` (between `k` and `k + 2`, sample
    /// `-1` being the start).
    Prior(usize),
    /// The motion prior at the start, between the state before it and the
    /// first sample.
    PriorAtStart,
}

/// A symmetric positive matrix stored as its lower band.
#[derive(Clone, Debug)]
struct Band {
    n: usize,
    width: usize,
    /// Row `i`, entry `d`: element `(i, i - d)`.
    lower: Vec<f64>,
}

impl Band {
    fn zeros(n: usize, width: usize) -> Self {
        Band {
            n,
            width,
            lower: vec![0.0; n * (width + 1)],
        }
    }

    fn index(&self, i: usize, j: usize) -> Option<usize> {
        let d = i.checked_sub(j)?;
        (d <= self.width && i < self.n).then_some(i * (self.width + 1) + d)
    }

    fn add(&mut self, i: usize, j: usize, v: f64) {
        if let Some(k) = self.index(i, j) {
            self.lower[k] += v;
        }
    }

    fn get(&self, i: usize, j: usize) -> f64 {
        self.index(i, j).map_or(0.0, |k| self.lower[k])
    }

    /// Solves `(A + lambda diag(A)) x = b` by banded Cholesky; `None` when
    /// it is not positive definite.
    fn solve_damped(&self, b: &DVector<f64>, lambda: f64) -> Option<DVector<f64>> {
        let mut l = self.clone();
        for i in 0..self.n {
            let d = self.get(i, i);
            l.add(i, i, lambda * d.max(1e-9));
        }
        let w = self.width;
        for i in 0..self.n {
            let j0 = i.saturating_sub(w);
            for j in j0..=i {
                let mut sum = l.get(i, j);
                for k in i.saturating_sub(w).max(j.saturating_sub(w))..j {
                    sum -= l.get(i, k) * l.get(j, k);
                }
                if i == j {
                    if sum <= 0.0 || !sum.is_finite() {
                        return None;
                    }
                    let root = sum.sqrt();
                    let k = l.index(i, i)?;
                    l.lower[k] = root;
                } else {
                    let k = l.index(i, j)?;
                    l.lower[k] = sum / l.get(j, j);
                }
            }
        }
        let mut y = b.clone();
        for i in 0..self.n {
            let mut sum = y[i];
            for k in i.saturating_sub(w)..i {
                sum -= l.get(i, k) * y[k];
            }
            y[i] = sum / l.get(i, i);
        }
        for i in (0..self.n).rev() {
            let mut sum = y[i];
            for k in i + 1..(i + w + 1).min(self.n) {
                sum -= l.get(k, i) * y[k];
            }
            y[i] = sum / l.get(i, i);
        }
        Some(y)
    }
}

/// The readings a scenario's controller sees: the same potentiometers,
/// noise draws and two-pose calibration as [`super::run::run`], calibrated
/// by the core's own [`TwoPoseCalibrator`], in radians, one per truth
/// sample (thumb, index, middle).
pub fn calibrated_readings(scenario: &GraspScenario, truth: &Truth) -> Vec<[[f64; 4]; 3]> {
    calibrated_readings_after(scenario, truth, CALIBRATION_SAMPLES)
}

/// [`calibrated_readings`] with `samples` averaged in each calibration pose
/// (the noise draws after the calibration move with it).
pub fn calibrated_readings_after(
    scenario: &GraspScenario,
    truth: &Truth,
    samples: u8,
) -> Vec<[[f64; 4]; 3]> {
    calibrated_readings_on(scenario, truth, samples, &Jig::DEFAULT)
}

/// [`calibrated_readings_after`] with the calibration's second pose on
/// `jig` (the controller's is [`Jig::DEFAULT`]).
pub fn calibrated_readings_on(
    scenario: &GraspScenario,
    truth: &Truth,
    samples: u8,
    jig: &Jig,
) -> Vec<[[f64; 4]; 3]> {
    let sensors = Sensors::of(scenario);
    let mut calibration_rng = SplitMix64::new(scenario.seed ^ CALIBRATION_NOISE_STREAM);
    let mut rng = SplitMix64::new(scenario.seed);
    let noise = scenario.noise_counts_rms;
    let mut calibrator = TwoPoseCalibrator::new();
    let mut calibration = None;
    for (pose, angles) in [(0, [0.0; CHANNELS]), (1, jig_angles_deg(jig))] {
        if pose == 0 {
            calibrator.capture_zero(samples);
        } else {
            calibrator.capture_jig(samples);
        }
        for _ in 0..samples {
            let counts = sensors.read(&angles, noise, &mut calibration_rng);
            if let Some(CaptureDone::Calibrated(Ok(c))) = calibrator.feed(&counts, jig) {
                calibration = Some(c);
            }
        }
    }
    let calibration = calibration.unwrap_or_default();
    truth
        .steps
        .iter()
        .map(|step| {
            let counts = sensors.read(&channel_angles(&step.state.q), noise, &mut rng);
            let posture = calibration.posture(&counts);
            core::array::from_fn(|f| {
                core::array::from_fn(|j| posture.angles[f][j].degrees().to_radians())
            })
        })
        .collect()
}

/// One estimator's errors over a run, against the truth.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Errors {
    /// Worst orientation error, degrees.
    pub worst_orientation_deg: f64,
    /// Root mean square, degrees.
    pub rms_orientation_deg: f64,
    /// Worst position error, mm.
    pub worst_position_mm: f64,
}

impl Errors {
    fn of<'a>(estimates: impl Iterator<Item = (&'a TrackState<f64>, &'a TrackState<f64>)>) -> Self {
        let mut e = Errors::default();
        let (mut sum, mut n) = (0.0f64, 0.0f64);
        for (estimate, truth) in estimates {
            let o = rotation_error_deg(&estimate.orientation, &truth.orientation);
            e.worst_orientation_deg = e.worst_orientation_deg.max(o);
            e.worst_position_mm = e
                .worst_position_mm
                .max((estimate.position - truth.position).norm());
            sum += o * o;
            n += 1.0;
        }
        e.rms_orientation_deg = (sum / n.max(1.0)).sqrt();
        e
    }
}

/// The online tracker and the floors on the same readings from the same
/// start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorComparison {
    /// The core's `f32` tracker behind the controller's reading filter.
    pub online: Errors,
    /// The batch estimate without a motion prior, when asked for.
    pub maximum_likelihood: Option<Errors>,
    /// The batch estimate with the motion prior: the floor.
    pub floor: Errors,
    /// The floor's solve.
    pub report: BatchReport,
}

impl MotionPrior {
    /// The largest second difference of each kind over `truth`'s samples,
    /// at least 0.01 mm and 1e-4 rad: a prior that allows every
    /// acceleration the motion has and no more. It knows the motion's
    /// scale, which no online estimator does, so the floor it gives is
    /// optimistic: a lower bound, as a floor should be.
    pub fn of_truth(truth: &[TrackState<f64>]) -> Self {
        let mut prior = MotionPrior {
            position_mm: 0.01,
            orientation_rad: 1e-4,
            joint_rad: 1e-4,
        };
        for w in truth.windows(3) {
            let (before, now, after) = (&w[0], &w[1], &w[2]);
            let dp = after.position - 2.0 * now.position + before.position;
            prior.position_mm = prior.position_mm.max(dp.amax());
            let turn_in = rotation_log(&(before.orientation.transpose() * now.orientation));
            let turn_out = rotation_log(&(now.orientation.transpose() * after.orientation));
            prior.orientation_rad = prior.orientation_rad.max((turn_out - turn_in).amax());
            for i in 0..3 {
                for j in 0..4 {
                    let d = after.q[i][j] - 2.0 * now.q[i][j] + before.q[i][j];
                    prior.joint_rad = prior.joint_rad.max(d.abs());
                }
            }
        }
        prior
    }
}

/// The controller's own grasp session on `readings` (one per truth sample,
/// every sample usable): the initial grasp from the hold's average, then
/// one tracking step per sample behind the reading window
/// ([`GraspConfig::average_adult`], lag and all). The sample whose answer
/// ended the initial grasp, the tracker's state then (its start) and the
/// surfaces it estimated, and the estimate of every later sample it
/// described (`(sample, state)`, the lag behind the sample it answered).
pub struct OnlineRun {
    /// The sample the initial grasp ended on.
    pub started_at: usize,
    /// The tracker's state there.
    pub start: TrackState<f64>,
    /// The surfaces under the fingertips, from the initial grasp.
    pub surfaces: [Surface<f64>; 3],
    /// `(sample described, estimate)`.
    pub estimates: Vec<(usize, TrackState<f64>)>,
}

/// Runs [`OnlineRun`]'s session on `readings`.
pub fn online_run(
    scenario: &GraspScenario,
    truth: &Truth,
    readings: &[[[f64; 4]; 3]],
) -> Result<OnlineRun, String> {
    let mut session = GraspSession::new(GraspConfig::average_adult());
    let centimm = |v: f64| (v * 100.0).round() as i16;
    let shape = match truth.shape {
        ObjectShape::Cylinder { a, b, c } => {
            session.set_heights(&GraspHeights {
                heights_centimm: [a, b, c].map(centimm),
            });
            GraspShape::Cylinder
        }
        ObjectShape::Sphere { a, b, c } => {
            session.set_heights(&GraspHeights {
                heights_centimm: [a, b, c].map(centimm),
            });
            GraspShape::Sphere
        }
        ObjectShape::Parallelepiped {
            length,
            height,
            e,
            a,
            b,
            c,
        } => {
            session.set_box(&GraspBox {
                length_centimm: centimm(length),
                height_centimm: centimm(height),
                thumb_offset_centimm: centimm(e),
            });
            session.set_heights(&GraspHeights {
                heights_centimm: [a, b, c].map(centimm),
            });
            GraspShape::Parallelepiped
        }
    };
    let unknown = if scenario.unknown_name == "case-2" {
        UnknownSet::Case2
    } else {
        UnknownSet::Case1
    };
    session.command(&GraspCommand {
        action: GraspAction::Grasp,
        shape,
        unknown,
        nominal_centimm: (scenario.nominal_dimension * 100.0).round() as u16,
        samples: scenario.grasp_samples,
    });
    let mut meter = Meter::new();
    let mut run: Option<OnlineRun> = None;
    for (k, r) in readings.iter().enumerate() {
        let angles: [f32; 12] = core::array::from_fn(|c| r[c / 4][c % 4] as f32);
        let event = session.sample(angles, true, [0; 3], false, 1, &mut meter);
        match (&mut run, session.tracker()) {
            (None, Some(tracker)) => {
                let (_, surfaces) = tracker.geometry();
                run = Some(OnlineRun {
                    started_at: k,
                    start: to_f64_state(tracker.state()),
                    surfaces: surfaces.map(to_f64_surface),
                    estimates: Vec::new(),
                });
            }
            (Some(run), Some(tracker)) => {
                // The frames say which sample they describe.
                if let GraspEvent::Pose(frames) = event
                    && !frames.position.held
                    && let Some(at) = k.checked_sub(usize::from(frames.orientation.lag))
                {
                    run.estimates.push((at, to_f64_state(tracker.state())));
                }
            }
            _ => {}
        }
    }
    run.ok_or_else(|| "the initial grasp did not end".to_string())
}

/// Runs the controller's grasp session ([`online_run`]: the initial grasp,
/// then the tracker behind its reading window) and the batch floor on
/// `scenario`'s readings (`exact`: the truth's joint angles instead), the
/// floor from the tracker's start (the initial grasp's pose, contacts and
/// surfaces), and measures both against the truth over every sample after
/// the start that both estimated. `maximum_likelihood`: also the batch
/// without the motion prior (about five times slower).
pub fn compare(
    scenario: &GraspScenario,
    exact: bool,
    maximum_likelihood: bool,
) -> Result<FloorComparison, String> {
    let truth = ground_truth(scenario).map_err(|e| e.to_string())?;
    let readings: Vec<[[f64; 4]; 3]> = if exact {
        truth.steps.iter().map(|s| s.state.q).collect()
    } else {
        calibrated_readings(scenario, &truth)
    };
    let online = online_run(scenario, &truth, &readings)?;
    let first = online.started_at;
    let start = online.start;
    let later = readings.get(first + 1..).ok_or("the run is too short")?;
    let truths: Vec<TrackState<f64>> = truth.steps[first + 1..].iter().map(|s| s.state).collect();
    // The floor's starting guess: the online estimate where there is one.
    let mut guess: Vec<TrackState<f64>> = vec![start; later.len()];
    for (at, state) in &online.estimates {
        if let Some(slot) = at.checked_sub(first + 1).and_then(|i| guess.get_mut(i)) {
            *slot = *state;
        }
    }
    let options = BatchOptions {
        // One LSB of quantisation is 1/sqrt(12) LSB rms beside the noise.
        reading_sigma_rad: BatchOptions::default().reading_sigma_rad
            * (scenario.noise_counts_rms.powi(2) + 1.0 / 12.0).sqrt(),
        ..BatchOptions::default()
    };
    let mut with_truth = vec![truth.steps[first].state];
    with_truth.extend_from_slice(&truths);
    let batch = Batch {
        fingers: &truth.fingers,
        surfaces: &online.surfaces,
        options,
        prior: Some(MotionPrior::of_truth(&with_truth)),
        // Still before the start: the hold.
        before_start: Some(start),
    };
    let (floor, report) = batch.solve(&start, later, &guess);
    // Both over the samples the online tracker described after the start.
    let described = |estimates: &[TrackState<f64>]| -> Errors {
        Errors::of(online.estimates.iter().filter_map(|(at, _)| {
            let i = at.checked_sub(first + 1)?;
            Some((estimates.get(i)?, truths.get(i)?))
        }))
    };
    let online_errors = Errors::of(online.estimates.iter().filter_map(|(at, state)| {
        let i = at.checked_sub(first + 1)?;
        Some((state, truths.get(i)?))
    }));
    let maximum_likelihood = maximum_likelihood.then(|| {
        let batch = Batch {
            prior: None,
            ..batch
        };
        let (estimate, _) = batch.solve(&start, later, &floor);
        described(&estimate)
    });
    Ok(FloorComparison {
        online: online_errors,
        maximum_likelihood,
        floor: described(&floor),
        report,
    })
}

fn to_f64_surface(s: Surface<f32>) -> Surface<f64> {
    match s {
        Surface::Cylinder { radius } => Surface::Cylinder {
            radius: f64::from(radius),
        },
        Surface::Sphere { radius } => Surface::Sphere {
            radius: f64::from(radius),
        },
        Surface::BoxFace { side, half_width } => Surface::BoxFace {
            side: f64::from(side),
            half_width: f64::from(half_width),
        },
    }
}

fn to_f64_state(s: &TrackState<f32>) -> TrackState<f64> {
    TrackState {
        position: s.position.map(f64::from),
        orientation: orthonormalise(&s.orientation.map(f64::from)),
        contacts: s.contacts.map(|c| Contact {
            alpha: f64::from(c.alpha),
            beta: f64::from(c.beta),
            eta: f64::from(c.eta),
            zeta: f64::from(c.zeta),
        }),
        q: s.q.map(|f| f.map(f64::from)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pseudo-random symmetric positive definite matrix of half-bandwidth
    /// `w`, dense.
    fn banded(n: usize, w: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = SplitMix64::new(seed);
        let mut l = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for j in i.saturating_sub(w)..=i {
                l[(i, j)] = rng.next_unit() - 0.5 + if i == j { 2.0 } else { 0.0 };
            }
        }
        // L L^T has half-bandwidth w.
        &l * l.transpose()
    }

    #[test]
    fn the_banded_cholesky_solves_as_the_dense_one() {
        for (n, w, seed) in [(1, 0, 1), (7, 2, 2), (40, 5, 3), (95, 89, 4)] {
            let a = banded(n, w, seed);
            let mut band = Band::zeros(n, w);
            for i in 0..n {
                for j in i.saturating_sub(w)..=i {
                    band.add(i, j, a[(i, j)]);
                }
            }
            let b = DVector::from_fn(n, |i, _| (i as f64 * 0.37).sin());
            for lambda in [0.0, 0.1] {
                let mut damped = a.clone();
                for i in 0..n {
                    damped[(i, i)] += lambda * a[(i, i)];
                }
                let dense = damped.clone().cholesky().map(|c| c.solve(&b));
                let ours = band.solve_damped(&b, lambda);
                let (Some(dense), Some(ours)) = (dense, ours) else {
                    panic!("n {n}: not positive definite");
                };
                let error = (&dense - &ours).amax();
                assert!(
                    error.abs() <= 1e-9 * dense.amax().abs().max(1.0),
                    "n {n} w {w}: {error}"
                );
            }
        }
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_is_refused() {
        let mut band = Band::zeros(3, 1);
        band.add(0, 0, 1.0);
        band.add(1, 0, 2.0);
        band.add(1, 1, 1.0);
        band.add(2, 2, 1.0);
        assert!(
            band.solve_damped(&DVector::from_element(3, 1.0), 0.0)
                .is_none()
        );
    }

    #[test]
    fn the_rotation_log_inverts_the_rotation() {
        for v in [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(1e-7, 0.0, -2e-7),
            Vector3::new(0.0, 2.5, 0.0),
        ] {
            let back = rotation_log(&rotation(v));
            assert!((back - v).amax().abs() <= 1e-12, "{v:?}: {back:?}");
        }
    }
}
