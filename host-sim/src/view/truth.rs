//! What only the simulator knows, logged after a run beside the frames: the
//! true joint angles of a joint scenario, and the object's shape, true pose
//! and the tracker's errors of a grasp scenario.

use super::View;
use crate::exoskeleton::operator::true_angles;
use crate::files::grasp::GraspScenario;
use crate::files::scenario::Scenario;
use crate::runs::grasp::report::GraspReport;
use anyhow::Result;
use std::time::Duration;

/// The true angles of every sample of `scenario` (channel `4 f + j` is
/// finger `f`'s joint `j`), on the timelines of the frames: sample `k`
/// (from 1) at `(k - 1) / rate`.
pub fn joints(view: &mut View, scenario: &Scenario) -> Result<()> {
    for k in 0..scenario.samples() {
        let t = k as f64 / scenario.rate_hz;
        let angles = true_angles(scenario, t);
        let q: [[f64; 4]; 4] = core::array::from_fn(|f| {
            core::array::from_fn(|j| angles.get(4 * f + j).copied().unwrap_or(0.0))
        });
        view.truth_joints(k as i64 + 1, Duration::from_secs_f64(t), q)?;
    }
    view.flush()
}

/// The object's shape (static), its true pose and contact points every
/// tracked sample, and the errors of the tracked pose against it, at the
/// sample of the bus whose answer was tracked.
pub fn grasp(view: &mut View, scenario: &GraspScenario, report: &GraspReport) -> Result<()> {
    view.object_shape(&scenario.object)?;
    let surfaces = crate::runs::grasp::truth::surfaces(&scenario.object);
    for (sample, step) in report.trajectory.iter().zip(
        report
            .per_step
            .iter()
            .map(Some)
            .chain(std::iter::repeat(None)),
    ) {
        // On the frames' timelines: sample `n` of the bus at `(n - 1) / rate`.
        let index = sample.sample as i64;
        let time = sample.sample.saturating_sub(1) as f64 / scenario.rate_hz;
        let (position_error, orientation_error) =
            step.map_or((f64::NAN, f64::NAN), |s| (s.position_mm, s.orientation_deg));
        view.truth_object(
            index,
            Duration::from_secs_f64(time),
            sample.true_position,
            sample.true_angles_deg,
            position_error,
            orientation_error,
        )?;
        let contacts: Vec<_> = surfaces
            .iter()
            .zip(sample.true_contacts)
            .map(|(surface, [eta, zeta])| surface.at(eta, zeta).0)
            .collect();
        view.truth_contacts(&contacts)?;
    }
    view.flush()
}
