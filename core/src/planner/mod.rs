//! The bio-inspired power-grasp planner (seed 001): the posture that
//! minimises the joints' distances from the object (Nelder-Mead over the
//! CMC x-coordinate and the inclination `alpha`), then logarithmic-spiral
//! fingertip paths with DIP = 2/3 PIP.
//!
//! * [`posture`]: the hand, the object, the wrap, eq. (1) and its minimum.
//! * [`trajectory`]: the spirals (eq. 8-12), the time law and the inverse
//!   kinematics.
//!
//! A [`GraspPlan`] holds the optimum and one spiral per finger; joint angles
//! at any instant are computed when asked ([`GraspPlan::angles_at`]), so a
//! trajectory costs no storage. The formulation, and where the text is
//! missing and a choice was made, is `docs/planner.md`.

pub mod posture;
pub mod trajectory;

pub use posture::{
    Cylinder, FingerPosture, HandPosture, PlannerHand, PostureError, objective, optimise, posture,
};
pub use trajectory::{FingerPath, IkError, Spiral, forward_kinematics, inverse_kinematics};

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
}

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
    /// Plans a grasp of `object` from the search start `start`
    /// (`[x mm, alpha degrees]`), closing in `duration` seconds.
    pub fn new(
        hand: &PlannerHand<T>,
        object: &Cylinder<T>,
        start: [T; 2],
        options: &NelderMeadOptions,
        duration: T,
    ) -> Result<Self, PlanError> {
        let (posture, search) =
            optimise(hand, object, start, options).map_err(PlanError::Posture)?;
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
                })?,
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
