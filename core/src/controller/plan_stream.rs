//! The stream of a grasp plan: one sample of the spirals per profile tick,
//! on one clock from the stream's first tick, following the plan it is
//! given; when the plan changes (a better posture found while the search
//! goes on, then the optimum), what the last sample differed from the new
//! plan's at the same instant is faded out by the minimum-jerk law over the
//! rest of the closing motion, at least [`BLEND_SAMPLES`] ticks. So the
//! stream never jumps, and it ends in the last plan's final posture.

use crate::joint_model::{ProfileShape, ShapeProgress};
use crate::planner::{GraspPlan, IkError};

/// Ticks over which a change of plan fades at least (0.2 s at 50 Hz), when
/// it comes near or after the end of the closing motion.
pub const BLEND_SAMPLES: u32 = 10;

/// Joint angles of the planned fingers, radians: index, middle, ring,
/// little as (MCP, PIP, DIP).
pub(super) type PlanAngles = [[f32; 3]; 4];

/// A plan being streamed.
#[derive(Clone, Copy, Debug)]
pub(super) struct PlanStream {
    /// The plan followed.
    plan: GraspPlan<f32>,
    /// The next sample's index: its instant is `next` periods after the
    /// stream's first sample (the clock counts ticks, so the same request
    /// gives the same frames whatever the loop's jitter).
    next: u32,
    /// The angles last streamed.
    last: Option<PlanAngles>,
    /// The last change of plan, fading.
    blend: Option<Blend>,
}

/// What the stream's last sample differed from the plan that replaced the
/// one it followed, faded out from sample `from` (whole) over `samples`
/// ticks.
#[derive(Clone, Copy, Debug)]
struct Blend {
    offset: PlanAngles,
    from: u32,
    samples: u32,
}

impl PlanStream {
    /// A stream of `plan` from its start.
    pub(super) fn new(plan: GraspPlan<f32>) -> Self {
        PlanStream {
            plan,
            next: 0,
            last: None,
            blend: None,
        }
    }

    /// The plan followed.
    pub(super) fn plan(&self) -> &GraspPlan<f32> {
        &self.plan
    }

    /// Follows `plan` from now on, from where the stream is: the last
    /// sample's difference from `plan` at its instant fades out over the
    /// rest of the closing motion (at least [`BLEND_SAMPLES`] ticks). A
    /// plan without angles there is followed without a fade.
    pub(super) fn follow(&mut self, plan: GraspPlan<f32>, period: f32) {
        self.blend = match (self.last, self.next.checked_sub(1)) {
            (Some(last), Some(from)) => Blend::new(&last, from, &plan, period),
            _ => None,
        };
        self.plan = plan;
    }

    /// The next sample's angles, `period` seconds a tick.
    pub(super) fn sample(&mut self, period: f32) -> Result<PlanAngles, IkError> {
        let sample = self.next;
        let mut angles = self.plan.angles_at(sample as f32 * period)?;
        if let Some(blend) = &self.blend {
            blend.apply(sample, &mut angles);
            if sample >= blend.ends() {
                self.blend = None;
            }
        }
        self.next = sample.saturating_add(1);
        self.last = Some(angles);
        Ok(angles)
    }

    /// True until the closing motion and any fade are over (the final
    /// posture held after them is no longer a plan in progress).
    pub(super) fn moving(&self, period: f32) -> bool {
        self.next as f32 * period <= self.plan.duration || self.blend.is_some()
    }
}

impl Blend {
    /// From `last`, streamed as sample `from`, to `plan`; `None` when the
    /// plan has no angles at that instant.
    fn new(last: &PlanAngles, from: u32, plan: &GraspPlan<f32>, period: f32) -> Option<Self> {
        let at = from as f32 * period;
        let angles = plan.angles_at(at).ok()?;
        let mut offset = [[0.0; 3]; 4];
        for ((slot, last), now) in offset.iter_mut().zip(last).zip(&angles) {
            for ((o, l), n) in slot.iter_mut().zip(last).zip(now) {
                *o = *l - *n;
            }
        }
        let left = (plan.duration - at) / period;
        let samples = if left.is_finite() && left > BLEND_SAMPLES as f32 {
            // Rounded up: the fade ends at or after the motion's end.
            let whole = left as u32;
            whole.saturating_add(u32::from((whole as f32) < left))
        } else {
            BLEND_SAMPLES
        };
        Some(Blend {
            offset,
            from,
            samples,
        })
    }

    /// Adds the faded difference at sample `sample` to `angles`.
    fn apply(&self, sample: u32, angles: &mut PlanAngles) {
        let progress = sample.saturating_sub(self.from) as f32 / self.samples as f32;
        let weight = 1.0 - ProfileShape::MinimumJerk.progress(progress);
        for (slot, offset) in angles.iter_mut().zip(&self.offset) {
            for (a, o) in slot.iter_mut().zip(offset) {
                *a += *o * weight;
            }
        }
    }

    /// The sample from which the plan's own angles stream.
    fn ends(&self) -> u32 {
        self.from.saturating_add(self.samples)
    }
}
