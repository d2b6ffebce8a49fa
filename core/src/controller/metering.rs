//! The cost table on the bus: every call of the controller metered on the
//! board's cycle counter, one figure per 50 Hz period and mode, reported on
//! a `CostRequest` (`docs/performance.md`).

use super::Controller;
use super::outbox::Outbox;
use crate::cost::{CycleCounter, Meter, Stage};
use crate::wire::{
    CostAction, CostRequest, Footprint, MessageKind, Mode, StageCostReport, StageTotalReport,
};

impl Controller {
    /// Meters every stage with `counter` from now on ([`crate::cost`]).
    pub fn set_cycle_counter(&mut self, counter: CycleCounter) {
        self.meter.set_counter(counter);
    }

    /// The cost table (empty without a cycle counter).
    pub const fn meter(&self) -> &Meter {
        &self.meter
    }

    /// True once after a [`CostAction::Report`] request: the firmware then
    /// measures its memory and answers with [`Controller::report_footprint`].
    pub fn take_footprint_request(&mut self) -> bool {
        core::mem::take(&mut self.footprint_requested)
    }

    /// Sends the firmware's [`Footprint`].
    pub fn report_footprint<const N: usize>(
        &mut self,
        footprint: Footprint,
        outbox: &mut Outbox<N>,
    ) {
        self.send(&footprint.into(), outbox);
    }

    /// Adds a call's ticks to the current period and closes the period when
    /// the call ended one.
    pub(super) fn close_call(&mut self, ticks: u32) {
        self.period_ticks = self.period_ticks.saturating_add(ticks);
        if let Some(mode) = self.period_ends.take() {
            let stage = match mode {
                Mode::Idle => Stage::StepIdle,
                Mode::Exoskeleton => Stage::StepExoskeleton,
                Mode::Profile => Stage::StepProfile,
            };
            self.meter.record(stage, self.period_ticks);
            self.period_ticks = 0;
        }
    }

    pub(super) fn cost_request<const N: usize>(
        &mut self,
        request: &CostRequest,
        outbox: &mut Outbox<N>,
    ) {
        match request.action {
            CostAction::Report => {
                for stage in Stage::ALL {
                    let cost = self.meter.cost(stage);
                    if cost.calls == 0 {
                        continue;
                    }
                    let calls = u16::try_from(cost.calls).unwrap_or(u16::MAX);
                    self.send(
                        &StageCostReport {
                            stage,
                            calls,
                            max_ticks: cost.max,
                        }
                        .into(),
                        outbox,
                    );
                    self.send(
                        &StageTotalReport {
                            stage,
                            total_ticks: cost.total,
                        }
                        .into(),
                        outbox,
                    );
                }
                self.footprint_requested = true;
            }
            CostAction::Reset => self.meter.reset(),
            // Up to 65 535 kernel calls in one step: only while nothing
            // waits for a command (idle), refused otherwise.
            CostAction::Probe { stage, .. } if self.mode() != Mode::Idle => {
                self.reject_command_from(MessageKind::CostRequest, stage.code(), outbox);
            }
            CostAction::Probe { stage, repetitions } => {
                #[cfg(feature = "probes")]
                super::probe::run(self, stage, repetitions);
                #[cfg(not(feature = "probes"))]
                let _ = (stage, repetitions);
            }
        }
    }
}
