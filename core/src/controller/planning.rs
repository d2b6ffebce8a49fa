//! Power-grasp plans in [`Mode::Profile`] (seed 001): a `PlanRequest` starts
//! a [`PlanJob`]. The job is background work ([`Controller::work`]): the
//! loop runs it a slice at a time in the idle time between its steps, each
//! profile period a share of fingers
//! ([`crate::controller::PlannerConfig::fingers_per_period`]), and takes the
//! bus's frames between slices. Its `PlanResult` goes out when it is done.
//!
//! The stream does not wait for it: from the first profile tick after the
//! request the hand pre-shapes, its fingers opening (the MCPs extending),
//! and when the search is done each finger closes onto the optimum along
//! the closing the search certified clear of the object
//! ([`PlanStream`], [`crate::planner::Closing`]).
//!
//! The share is counted in fingers, not in time, so the same requests give
//! the same frames on every board and in process; the period's instructions
//! are metered as [`Stage::PlanningPeriod`](crate::cost::Stage).
//!
//! Without the `planner` feature every request is refused.

use super::Controller;
#[cfg(feature = "planner")]
use super::mode::{ModeState, Profile};
use super::outbox::Outbox;
use crate::wire::{MessageKind, PlanOutcome, PlanRequest, PlanResult};
#[cfg(feature = "planner")]
use crate::{cost::Stage, posture::JointAngle, real::Real, wire::FINGERS, wire::JointCommand};

#[cfg(feature = "planner")]
use super::plan_stream::PlanStream;
#[cfg(feature = "planner")]
use crate::planner::PlanJob;
#[cfg(doc)]
use crate::wire::Mode;

/// The plan of [`Mode::Profile`].
#[cfg(feature = "planner")]
#[allow(
    clippy::large_enum_variant,
    reason = "no heap to box into: the controller lives in static memory, sized for its largest state"
)]
#[derive(Clone, Debug)]
pub(super) enum PlanState {
    /// None requested, or the last one ended.
    None,
    /// Being computed, in slices in the idle time.
    Planning {
        /// The search and the trajectory.
        job: PlanJob<f32>,
        /// Counter ticks of the slices so far.
        ticks: u32,
        /// Fingers this period may still wrap.
        share: u16,
        /// Counter ticks of this period's slices.
        period_ticks: u32,
        /// The pre-shape streamed meanwhile.
        stream: PlanStream,
    },
    /// Being streamed: the optimum's closings.
    Streaming(PlanStream),
}

fn refused_plan(outcome: PlanOutcome) -> PlanResult {
    PlanResult {
        outcome,
        x_centimm: 0,
        alpha_centideg: 0,
        evaluations: 0,
    }
}

impl Controller {
    /// Starts planning a power grasp (profile mode): the work is done a
    /// slice at a time in the idle time ([`Controller::work`]), starting
    /// with a full period's share; the result is sent when it is done and
    /// the stream starts at the next profile tick.
    pub(super) fn plan_grasp<const N: usize>(
        &mut self,
        request: &PlanRequest,
        outbox: &mut Outbox<N>,
    ) {
        #[cfg(feature = "planner")]
        if let (ModeState::Profile(profile), Some(planner)) = (&mut self.mode, self.config.planner)
        {
            let degree = core::f32::consts::PI / 180.0;
            let object = crate::planner::Cylinder {
                radius: f32::from(request.radius_decimm) * 0.1,
                x: f32::from(request.x_decimm) * 0.1,
                z: f32::from(request.z_decimm) * 0.1,
                inclination: f32::from(request.inclination_twentieth_deg) * 0.05 * degree,
            };
            // `fminsearch` starts with the hand aligned with the axis (alpha
            // = beta) and its MCP row over it: the MCP of a finger on the
            // palm's midline is at `x + a0 R_z(beta) x`, whose offset from
            // the axis across it is `(x - x_o) cos(beta) + a0`.
            let method = match planner.method {
                crate::planner::SearchMethod::Fminsearch { .. } => {
                    crate::planner::SearchMethod::Fminsearch {
                        start: [
                            object.x - planner.hand.palm / object.inclination.cosine(),
                            f32::from(request.inclination_twentieth_deg) * 0.05,
                        ],
                    }
                }
                global => global,
            };
            let duration = f32::from(request.duration_quarter_s) * 0.25;
            profile.plan = PlanState::Planning {
                job: PlanJob::with_method(
                    &planner.hand,
                    &object,
                    &method,
                    &planner.search,
                    duration,
                )
                .sampled_every(self.config.profile_period.total_micros() as f32 * 1e-6),
                ticks: 0,
                share: planner.fingers_per_period,
                period_ticks: 0,
                stream: PlanStream::preshape(planner.hand.mcp_extension),
            };
            return;
        }
        #[cfg(not(feature = "planner"))]
        let _ = request;
        self.reject_command_from(MessageKind::PlanRequest, 0, outbox);
        self.send(&refused_plan(PlanOutcome::Refused).into(), outbox);
    }

    /// Ends the plan being computed or streamed.
    #[cfg(any(feature = "profile", feature = "planner"))]
    pub(super) fn stop_plan(&mut self) {
        #[cfg(feature = "planner")]
        if let ModeState::Profile(profile) = &mut self.mode {
            profile.plan = PlanState::None;
        }
    }

    /// The profile tick's part in a plan being computed: a new period's
    /// share of fingers.
    pub(super) fn plan_period(&mut self) {
        #[cfg(feature = "planner")]
        if let (
            ModeState::Profile(Profile {
                plan: PlanState::Planning { share, .. },
                ..
            }),
            Some(planner),
        ) = (&mut self.mode, self.config.planner)
        {
            *share = planner.fingers_per_period;
        }
    }

    /// True while background work is due now: a plan being computed with
    /// fingers left in this period's share. A loop calls
    /// [`Controller::work`] until it is false (taking the bus's frames in
    /// between), then sleeps until [`Controller::poll_at`].
    pub fn has_work(&self) -> bool {
        #[cfg(feature = "planner")]
        if let ModeState::Profile(Profile {
            plan: PlanState::Planning { share, .. },
            ..
        }) = &self.mode
        {
            return *share > 0;
        }
        false
    }

    /// One slice of background work, if any is due
    /// ([`Controller::has_work`]): at most
    /// [`crate::controller::PlannerConfig::fingers_per_step`] fingers of
    /// the plan in progress, about 32 000 instructions each on the M4F
    /// (`planning-slice` in docs/performance.md). When the plan is done its
    /// result goes out and the stream closes onto the optimum from the next
    /// profile tick. Returns [`Controller::has_work`] after the slice.
    pub fn work<const N: usize>(&mut self, outbox: &mut Outbox<N>) -> bool {
        self.plan_slice(outbox);
        self.has_work()
    }

    /// One slice of the plan in progress.
    fn plan_slice<const N: usize>(&mut self, outbox: &mut Outbox<N>) {
        #[cfg(feature = "planner")]
        {
            let Some(planner) = self.config.planner else {
                return;
            };
            let ModeState::Profile(Profile {
                plan:
                    PlanState::Planning {
                        job,
                        ticks,
                        share,
                        period_ticks,
                        stream,
                    },
                ..
            }) = &mut self.mode
            else {
                return;
            };
            if *share == 0 {
                return;
            }
            let fingers = planner.fingers_per_step.max(1).min(*share);
            let slice = self.meter.start();
            let done = job.advance(usize::from(fingers));
            let slice_ticks = self.meter.stop(Stage::PlanningSlice, slice);
            *ticks = ticks.saturating_add(slice_ticks);
            *period_ticks = period_ticks.saturating_add(slice_ticks);
            *share -= fingers;
            if *share == 0 || done.is_some() {
                self.meter.record(Stage::PlanningPeriod, *period_ticks);
                *period_ticks = 0;
            }
            let Some(planned) = done else {
                return;
            };
            let total = *ticks;
            let mut stream = *stream;
            self.stop_plan();
            self.meter.record(Stage::Planning, total);
            let plan = match planned {
                Ok(plan) => plan,
                Err(_) => {
                    self.reject_command_from(MessageKind::PlanRequest, 1, outbox);
                    self.send(&refused_plan(PlanOutcome::NoPosture).into(), outbox);
                    return;
                }
            };
            let degree = core::f32::consts::PI / 180.0;
            let centi = |v: f32| {
                let scaled = v * 100.0;
                if scaled.is_nan() {
                    0
                } else {
                    (scaled + if scaled < 0.0 { -0.5 } else { 0.5 }) as i16
                }
            };
            let result = PlanResult {
                outcome: PlanOutcome::Planned,
                x_centimm: centi(plan.posture.x),
                alpha_centideg: centi(plan.posture.alpha / degree),
                evaluations: u16::try_from(plan.search.evaluations).unwrap_or(u16::MAX),
            };
            self.send(&result.into(), outbox);
            stream.close(plan);
            if let ModeState::Profile(profile) = &mut self.mode {
                profile.plan = PlanState::Streaming(stream);
            }
        }
        #[cfg(not(feature = "planner"))]
        let _ = outbox;
    }

    /// The streamed plan's joint angles now, if a plan is streaming or
    /// being computed with a posture found: index, middle and ring on the
    /// wire's fingers 1-3 as (MCP, 0, PIP, DIP); the thumb (not planned)
    /// and the little finger (not on the wire) are left out. False when no
    /// plan streams (the fingers keep their other commands).
    pub(super) fn command_plan<const N: usize>(&mut self, outbox: &mut Outbox<N>) -> bool {
        #[cfg(feature = "planner")]
        {
            let period = self.config.profile_period.total_micros() as f32 * 1e-6;
            let ModeState::Profile(Profile { plan: state, .. }) = &mut self.mode else {
                return false;
            };
            let stream = match state {
                PlanState::Planning { stream, .. } | PlanState::Streaming(stream) => stream,
                _ => return false,
            };
            let mark = self.meter.start();
            let angles = stream.sample(period);
            self.meter.stop(Stage::PlanSample, mark);
            let Ok(angles) = angles else {
                self.stop_plan();
                self.reject_command_from(MessageKind::PlanRequest, 3, outbox);
                return true;
            };
            let mdeg = |rad: f32| {
                let v = rad * (180_000.0 / core::f32::consts::PI);
                JointAngle::from_millidegrees(if v.is_nan() {
                    0
                } else {
                    (v + if v < 0.0 { -0.5 } else { 0.5 }) as i32
                })
            };
            for (finger, [mcp, pip, dip]) in (1u8..).zip(angles).take(FINGERS - 1) {
                let wire = [mdeg(mcp), JointAngle::ZERO, mdeg(pip), mdeg(dip)];
                if let Some(command) = JointCommand::from_angles(finger, false, wire) {
                    self.send(&command.into(), outbox);
                }
            }
            true
        }
        #[cfg(not(feature = "planner"))]
        {
            let _ = outbox;
            false
        }
    }
}
