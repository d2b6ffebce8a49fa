//! What a grasp run reports: the errors per step, the trajectories for the
//! plots, and the whole run's figures against the targets.

use crate::files::grasp::Targets;
use serde::Serialize;

/// The errors of one tracked step.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct StepError {
    /// Seconds from the start of the grasp.
    pub t_s: f64,
    /// |position - truth|, mm.
    pub position_mm: f64,
    /// Angle of the rotation from the truth to the estimate, degrees.
    pub orientation_deg: f64,
    /// Largest |re-solved joint - truth|, degrees.
    pub joints_deg: f64,
    /// The controller held the pose (step not converged).
    pub held: bool,
}

/// One sample of the reported and true trajectories, for plots.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct TrajectorySample {
    /// Seconds, from the motion's start.
    pub t_s: f64,
    /// The exoskeleton sample on the bus it answers (from 1, the
    /// calibration's samples first): the recordings' `sample` timeline.
    pub sample: usize,
    /// Estimated position, mm.
    pub position: [f64; 3],
    /// True position, mm.
    pub true_position: [f64; 3],
    /// Estimated pitch, yaw, roll, degrees.
    pub angles_deg: [f64; 3],
    /// True pitch, yaw, roll, degrees.
    pub true_angles_deg: [f64; 3],
    /// Re-solved joints (degrees).
    pub solved_deg: [f64; 6],
    /// Their true values.
    pub true_solved_deg: [f64; 6],
    /// Measured joints of thumb, index and middle (degrees, truth).
    pub joints_deg: [[f64; 4]; 3],
    /// True contact coordinates `(eta, zeta)` on the object.
    pub true_contacts: [[f64; 2]; 3],
}

/// The offline floor's figures for a run: the batch estimator that sees
/// the whole run at once (`super::floor`), from the controller's own
/// initial grasp, over the samples its session described.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FloorFigures {
    /// Worst orientation error, degrees.
    pub worst_orientation_deg: f64,
    /// Rms orientation error, degrees.
    pub rms_orientation_deg: f64,
    /// Worst position error, mm.
    pub worst_position_mm: f64,
    /// The run's worst orientation over the floor's: the tracker's figure
    /// of merit.
    pub ratio: f64,
}

/// The outcome of a run.
#[derive(Clone, Debug, Default, Serialize)]
pub struct GraspReport {
    /// Scenario name.
    pub scenario: String,
    /// `inproc` or `qemu`.
    pub target: String,
    /// `case-1` or `case-2`.
    pub unknown: String,
    /// Noise, counts rms.
    pub noise_counts_rms: f64,
    /// Samples sent (calibration, hold, motion).
    pub samples: usize,
    /// Frames received.
    pub frames_received: usize,
    /// The true dimension (R or l), mm.
    pub true_dimension_mm: f64,
    /// The initial grasp's estimate, mm.
    pub dimension_mm: f64,
    /// |estimate - truth|, mm.
    pub dimension_error_mm: f64,
    /// Initial-grasp iterations.
    pub grasp_iterations: u8,
    /// Tracked steps compared with the truth.
    pub steps: usize,
    /// Steps the controller held.
    pub held_steps: usize,
    /// Frame loss applied once tracking ran (`frame_loss`).
    pub frame_loss: f64,
    /// The mean length of its bursts, frames (`None`: each frame on its
    /// own).
    pub frame_loss_burst: Option<f64>,
    /// Potentiometer frames lost.
    pub frames_lost: usize,
    /// Samples without a tracking step (two or more of their frames lost,
    /// or the one lost group's last reading too old to stand in).
    pub untracked_samples: usize,
    /// Samples that lost one frame, tracked with that group's last reading
    /// (counted in `steps`).
    pub filled_samples: usize,
    /// Of `untracked_samples`, those due a step: four of their frames
    /// delivered, or three and the lost group's last reading at most
    /// `MAX_FILL_AGE` (16) samples old, which the controller fills from (a
    /// group lost for longer is a stream that is gone, its samples
    /// discarded by design).
    pub untracked_fillable: usize,
    /// Worst position error, mm.
    pub worst_position_mm: f64,
    /// Worst orientation error, degrees.
    pub worst_orientation_deg: f64,
    /// Worst re-solved joint error, degrees.
    pub worst_joints_deg: f64,
    /// Rms position error, mm.
    pub rms_position_mm: f64,
    /// Rms orientation error, degrees.
    pub rms_orientation_deg: f64,
    /// How far the object turned, degrees, and moved, mm (truth).
    pub rotation_deg: f64,
    /// See `rotation_deg`.
    pub translation_mm: f64,
    /// Faults the controller reported, by name.
    pub faults: Vec<String>,
    /// How often the controller recognised each grasp class (seed 004)
    /// from the tracked fingertips, by class code name.
    pub recognised: std::collections::BTreeMap<String, usize>,
    /// The targets the run was held to: the scenario's, loosened for its
    /// frame loss ([`Targets::under_loss`]).
    pub targets: Targets,
    /// The offline floor on the same readings (`handctl sim --floor`),
    /// when it was computed: the orientation is then judged against it too
    /// ([`super::run::judge`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub floor: Option<FloorFigures>,
    /// Every target met.
    pub passed: bool,
    /// What missed, in words.
    pub misses: Vec<String>,
    /// Per step.
    pub per_step: Vec<StepError>,
    /// The trajectories (for plots; not in the JSON summary).
    #[serde(skip)]
    pub trajectory: Vec<TrajectorySample>,
    /// Wall-clock seconds of the run (not in the JSON, which depends on the
    /// run alone).
    #[serde(skip)]
    pub wall_s: f64,
    /// FNV-1a 64 of every frame the controller sent, in order
    /// ([`crate::check::FrameDigest`]): equal on every target in virtual time.
    pub frames_digest: String,
}

impl GraspReport {
    /// ", in bursts of L frames on average" where the losses came in bursts.
    fn burst_words(&self) -> String {
        match self.frame_loss_burst {
            Some(burst) => format!(", in bursts of {burst} frames on average"),
            None => String::new(),
        }
    }

    /// A few lines for a terminal.
    pub fn summary(&self) -> String {
        let mut out = format!(
            "grasp scenario {} on {} ({}, noise {} counts rms)\n",
            self.scenario, self.target, self.unknown, self.noise_counts_rms
        );
        out += &format!(
            "samples        {} sent, {} frames received\n",
            self.samples, self.frames_received
        );
        out += &format!(
            "dimension      {:.2} mm estimated, {:.2} mm true (error {:.3} mm, {} iterations)\n",
            self.dimension_mm,
            self.true_dimension_mm,
            self.dimension_error_mm,
            self.grasp_iterations
        );
        out += &format!(
            "motion         {:.1} deg, {:.1} mm over {} tracked steps ({} held)\n",
            self.rotation_deg, self.translation_mm, self.steps, self.held_steps
        );
        if self.frame_loss > 0.0 {
            out += &format!(
                "frame loss     {:.0} %{}: {} frames lost, {} samples filled from a last reading, {} without a step ({} of them with three or four frames delivered)\n",
                self.frame_loss * 100.0,
                self.burst_words(),
                self.frames_lost,
                self.filled_samples,
                self.untracked_samples,
                self.untracked_fillable
            );
        }
        out += &format!(
            "position       worst {:.3} mm, rms {:.3} mm\n",
            self.worst_position_mm, self.rms_position_mm
        );
        out += &format!(
            "orientation    worst {:.3} deg, rms {:.3} deg\n",
            self.worst_orientation_deg, self.rms_orientation_deg
        );
        out += &format!("re-solved      worst {:.3} deg\n", self.worst_joints_deg);
        if let Some(floor) = &self.floor {
            out += &format!(
                "offline floor  orientation worst {:.3} deg, rms {:.3} deg; position worst {:.3} mm (the whole run at once, f64); the run's worst {:.2} times the floor's\n",
                floor.worst_orientation_deg,
                floor.rms_orientation_deg,
                floor.worst_position_mm,
                floor.ratio
            );
        }
        if !self.faults.is_empty() {
            out += &format!("faults         {}\n", self.faults.join(", "));
        }
        if !self.recognised.is_empty() {
            let classes: Vec<String> = self
                .recognised
                .iter()
                .map(|(k, v)| format!("{k} x{v}"))
                .collect();
            out += &format!("recognised     {}\n", classes.join(", "));
        }
        let t = &self.targets;
        out += &format!(
            "targets        position {} mm, orientation {} deg, re-solved {} deg, dimension {} mm{}\n",
            t.position_mm,
            t.orientation_deg,
            t.joints_deg,
            t.dimension_mm,
            if self.frame_loss > 0.0 {
                format!(
                    " (at {:.0} % frame loss{})",
                    self.frame_loss * 100.0,
                    self.burst_words()
                )
            } else if self.floor.is_some() {
                format!(
                    " (orientation: or within 1.1 times the offline floor where the floor is above {} deg)",
                    t.orientation_deg
                )
            } else {
                String::new()
            }
        );
        out += &format!("wall time      {:.2} s\n", self.wall_s);
        out += &format!(
            "result         {}\n",
            if self.passed { "PASS" } else { "FAIL" }
        );
        for miss in &self.misses {
            out += &format!("  - {miss}\n");
        }
        out
    }
}
