//! Cost accounting: how many ticks of the caller's cycle counter each stage
//! of the controller takes, kept in the controller and reported on the bus.
//!
//! The core never reads a clock; the firmware hands the controller a
//! [`CycleCounter`] (a function reading a free-running hardware counter)
//! with [`crate::controller::Controller::set_cycle_counter`]. Around every
//! stage the controller reads it twice and adds the difference to that
//! stage's [`StageCost`]: calls, total and worst case. Without a counter
//! (the simulator's in-process target) nothing is read and the table stays
//! empty.
//!
//! On QEMU's `mps2-an386` with `-icount shift=0`, every instruction is one
//! nanosecond of virtual time and the SysTick counter runs at 25 MHz, so one
//! tick is 40 instructions; `handctl bench target` turns the ticks into
//! instructions. On hardware the same counter gives processor cycles.
//!
//! ## Cost
//!
//! Two counter reads and a few additions per metered stage (about 20
//! instructions with the SysTick counter); 16 bytes per stage.

/// A free-running up-counter of the processor clock.
#[derive(Clone, Copy, Debug)]
pub struct CycleCounter {
    /// Reads the counter.
    pub read: fn() -> u32,
    /// Its width: differences are taken modulo `mask + 1`, so a stage may
    /// last up to one wrap of the counter.
    pub mask: u32,
}

impl CycleCounter {
    /// Ticks from `start` to now.
    pub fn since(&self, start: u32) -> u32 {
        (self.read)().wrapping_sub(start) & self.mask
    }
}

pub use handctl_wire::{STAGES, Stage};

/// The ticks one stage took.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StageCost {
    /// Times it ran (saturating).
    pub calls: u32,
    /// Ticks over all calls (saturating).
    pub total: u64,
    /// The longest call.
    pub max: u32,
}

impl StageCost {
    /// Adds one call of `ticks`.
    pub fn add(&mut self, ticks: u32) {
        self.calls = self.calls.saturating_add(1);
        self.total = self.total.saturating_add(u64::from(ticks));
        self.max = self.max.max(ticks);
    }
}

/// The controller's meter: an optional counter and one [`StageCost`] per
/// stage.
#[derive(Clone, Copy, Debug, Default)]
pub struct Meter {
    counter: Option<CycleCounter>,
    table: [StageCost; STAGES],
}

/// A started measurement (`None` without a counter).
#[derive(Clone, Copy, Debug)]
#[must_use]
pub struct Mark(Option<u32>);

impl Meter {
    /// A meter without a counter: records nothing.
    pub const fn new() -> Self {
        Meter {
            counter: None,
            table: [StageCost {
                calls: 0,
                total: 0,
                max: 0,
            }; STAGES],
        }
    }

    /// Uses `counter` from now on.
    pub fn set_counter(&mut self, counter: CycleCounter) {
        self.counter = Some(counter);
    }

    /// Whether a counter is set.
    pub fn is_counting(&self) -> bool {
        self.counter.is_some()
    }

    /// Starts a measurement.
    pub fn start(&self) -> Mark {
        Mark(self.counter.map(|c| (c.read)()))
    }

    /// Ticks since `mark` (0 without a counter).
    pub fn elapsed(&self, mark: Mark) -> u32 {
        match (self.counter, mark.0) {
            (Some(counter), Some(start)) => counter.since(start),
            _ => 0,
        }
    }

    /// Ends a measurement of `stage` started at `mark`; returns its ticks.
    pub fn stop(&mut self, stage: Stage, mark: Mark) -> u32 {
        let ticks = self.elapsed(mark);
        if mark.0.is_some() {
            self.record(stage, ticks);
        }
        ticks
    }

    /// Adds one call of `ticks` to `stage`; nothing without a counter (the
    /// table stays empty, as it does for measured stages).
    pub fn record(&mut self, stage: Stage, ticks: u32) {
        if !self.is_counting() {
            return;
        }
        if let Some(cost) = self.table.get_mut(usize::from(stage.code())) {
            cost.add(ticks);
        }
    }

    /// Adds `count` calls that took `ticks` together (the worst case is
    /// their mean).
    pub fn record_many(&mut self, stage: Stage, count: u32, ticks: u32) {
        if count == 0 || !self.is_counting() {
            return;
        }
        if let Some(cost) = self.table.get_mut(usize::from(stage.code())) {
            cost.calls = cost.calls.saturating_add(count);
            cost.total = cost.total.saturating_add(u64::from(ticks));
            cost.max = cost.max.max(ticks / count);
        }
    }

    /// The cost of `stage`.
    pub fn cost(&self, stage: Stage) -> StageCost {
        self.table
            .get(usize::from(stage.code()))
            .copied()
            .unwrap_or_default()
    }

    /// Forgets every recorded call.
    pub fn reset(&mut self) {
        self.table = [StageCost::default(); STAGES];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::sync::atomic::{AtomicU32, Ordering};

    static NOW: AtomicU32 = AtomicU32::new(0);

    fn read() -> u32 {
        NOW.load(Ordering::Relaxed)
    }

    #[test]
    fn records_calls_totals_and_the_worst_case_across_a_wrap() {
        let mut meter = Meter::new();
        let m = meter.start();
        assert_eq!(meter.stop(Stage::Decode, m), 0);
        assert_eq!(meter.cost(Stage::Decode), StageCost::default());
        meter.set_counter(CycleCounter {
            read,
            mask: 0x00FF_FFFF,
        });
        for (start, end) in [(10u32, 50u32), (0x00FF_FFF0, 0x0100_0010), (100, 110)] {
            NOW.store(start, Ordering::Relaxed);
            let m = meter.start();
            NOW.store(end, Ordering::Relaxed);
            meter.stop(Stage::Tracking, m);
        }
        let cost = meter.cost(Stage::Tracking);
        assert_eq!((cost.calls, cost.total, cost.max), (3, 40 + 32 + 10, 40));
        meter.reset();
        assert_eq!(meter.cost(Stage::Tracking), StageCost::default());
        for stage in Stage::ALL {
            assert_eq!(Stage::from_code(stage.code()), Some(stage));
        }
        assert_eq!(Stage::from_code(STAGES as u8), None);
    }
}
