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
//! **Closing, once the plan is done.** From the next tick the stream follows
//! each finger's certified closing from the MCP angle the pre-shape reached
//! ([`FingerPath::from_mcp`]), over the plan's duration, on its own clock,
//! and then holds the final posture: the optimum's. The closing starts at
//! rest in position where the pre-shape left it; only its velocity may
//! change there (the pre-shape may still be opening).

use crate::joint_model::{ProfileShape, ShapeProgress};
use crate::planner::{GraspPlan, IkError};

#[cfg(doc)]
use crate::planner::FingerPath;

/// Ticks of the pre-shape's opening (0.3 s at 50 Hz).
pub const PRESHAPE_SAMPLES: u32 = 15;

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

    /// Closes onto `plan` from the next sample, each finger's closing
    /// starting from the MCP angle of the last sample streamed.
    pub(super) fn close(&mut self, plan: GraspPlan<f32>) {
        let from = self.preshape_mcp(self.next.saturating_sub(1));
        let mut plan = plan;
        for path in plan.paths.iter_mut() {
            *path = path.from_mcp(from);
        }
        self.plan = Some(plan);
        self.closing_from = self.next;
    }

    /// The next sample's angles, `period` seconds a tick.
    pub(super) fn sample(&mut self, period: f32) -> Result<PlanAngles, IkError> {
        let sample = self.next;
        let angles = match &self.plan {
            None => [[self.preshape_mcp(sample), 0.0, 0.0]; 4],
            Some(plan) => {
                plan.angles_at(sample.saturating_sub(self.closing_from) as f32 * period)?
            }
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
