//! The stream of a grasp plan: one sample per profile tick from the first
//! tick after the request.
//!
//! **Pre-shape, while the search goes on.** The hand opens: every finger's
//! MCP extends by the hand's `mcp_extension` on a minimum-jerk law over
//! [`PRESHAPE_SAMPLES`] ticks, the PIP and DIP straight, then holds. A
//! straight finger turned away from the object is clear of it wherever the
//! hand is placed (its points lie on the palm's far side of the object), and
//! the posture search certifies that sweep for the placement it returns
//! ([`crate::planner::Closing`]). So the grasp starts moving at the first
//! tick without waiting for the posture, and nothing streamed depends on a
//! posture that may still change.
//!
//! **Closing, once the plan is done** and the pre-shape complete. From the
//! next tick the stream follows each finger's path from the pre-shaped hand
//! (the plan's paths start there, [`FingerPath::from_mcp`]): the seed's
//! spiral where every sample of it was checked clear, the certified closing
//! elsewhere, over the plan's duration, on its own clock, and then holds
//! the final posture: the optimum's.

use crate::joint_model::{ProfileShape, ShapeProgress};
use crate::planner::{GraspPlan, IkError};

#[cfg(doc)]
use crate::planner::FingerPath;

/// Ticks of the pre-shape's opening (0.1 s at 50 Hz): about as long as the
/// shipped plans' search, so the closing rarely waits for it.
pub const PRESHAPE_SAMPLES: u32 = 5;

/// Joint angles of the planned fingers, radians: index, middle, ring,
/// little as (MCP, PIP, DIP).
pub(super) type PlanAngles = [[f32; 3]; 4];

/// A plan's stream: the pre-shape until the plan is done, then its closing.
#[derive(Clone, Copy, Debug)]
pub(super) struct PlanStream {
    /// How far the pre-shape extends the MCPs, radians.
    extension: f32,
    /// The plan followed, from sample `closing_from` on.
    plan: Option<GraspPlan<f32>>,
    /// The first sample of the closing.
    closing_from: u32,
    /// The next sample's index, from the stream's first tick (the clock
    /// counts ticks, so the same request gives the same frames whatever the
    /// loop's jitter).
    next: u32,
}

impl PlanStream {
    /// The pre-shape of a hand whose MCPs may extend by `extension`
    /// radians along a path.
    pub(super) fn preshape(extension: f32) -> Self {
        PlanStream {
            extension: if extension.is_finite() {
                extension.max(0.0)
            } else {
                0.0
            },
            plan: None,
            closing_from: 0,
            next: 0,
        }
    }

    /// The pre-shape's MCP angle at sample `sample`.
    fn preshape_mcp(&self, sample: u32) -> f32 {
        let progress = sample as f32 / PRESHAPE_SAMPLES as f32;
        -self.extension * ProfileShape::MinimumJerk.progress(progress)
    }

    /// Closes onto `plan`, whose paths start from the pre-shaped hand: from
    /// the next sample, or from the pre-shape's last if it is still
    /// opening (its last sample is the paths' first).
    pub(super) fn close(&mut self, plan: GraspPlan<f32>) {
        self.plan = Some(plan);
        self.closing_from = self.next.max(PRESHAPE_SAMPLES);
    }

    /// The next sample's angles, `period` seconds a tick.
    pub(super) fn sample(&mut self, period: f32) -> Result<PlanAngles, IkError> {
        let sample = self.next;
        let angles = match &self.plan {
            Some(plan) if sample >= self.closing_from => {
                plan.angles_at((sample - self.closing_from) as f32 * period)?
            }
            _ => [[self.preshape_mcp(sample), 0.0, 0.0]; 4],
        };
        self.next = sample.saturating_add(1);
        Ok(angles)
    }

    /// True until the closing motion is over (the final posture held after
    /// it is no longer a plan in progress).
    pub(super) fn moving(&self, period: f32) -> bool {
        match &self.plan {
            None => true,
            Some(plan) => {
                self.next.saturating_sub(self.closing_from) as f32 * period <= plan.duration
            }
        }
    }
}
