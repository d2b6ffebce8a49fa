//! A target behind a faulty bus: the frame faults of a fault plan between
//! the exoskeleton and the controller (random and burst loss, duplication,
//! reordering within a stream, delay, bit corruption, a babbling sender,
//! the controller's bus-off), with their random draws. The sensor faults
//! (a stuck, open or shorted channel) act on the counts before they are
//! frames; they are the run's (`runs::faults`).
//!
//! A run drives it as any target, a sample a step: `advance(at)` to the
//! sample's instant (the bus-off windows open and close there), `send`
//! the sample's frames (held back), then `advance(at)` again, which puts
//! the step's deliveries on the bus: the late frames due now, the sample's
//! frames through the faults, the frames they overtook, the babble between
//! them. [`Faulty::deliveries`] says what was delivered, for the judges.

use super::Target;
use crate::exoskeleton::SplitMix64;
use crate::files::faults::{FaultKind, FaultPlan};
use crate::transport::TransportError;
use handctl_core::CanFrame;
use handctl_core::controller::TransportEvent;
use handctl_core::wire::MessageKind;
use handctl_core::wire::NodeId;
use std::time::Duration;

/// One potentiometer frame put on the bus in a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Delivery {
    /// The sample it belongs to.
    pub sample: usize,
    /// Its group (0-3).
    pub group: usize,
    /// The frame as delivered.
    pub frame: CanFrame,
    /// Its bits were flipped on the way.
    pub corrupted: bool,
}

/// A frame held back: the step to deliver it at, and whether it was
/// overtaken by its stream's next frame rather than delayed with its
/// sample.
#[derive(Clone, Copy, Debug)]
struct Late {
    step: usize,
    delivery: Delivery,
    overtaken: bool,
}

/// `target` behind the frame faults of `plan`.
pub struct Faulty<'a> {
    target: &'a mut dyn Target,
    plan: &'a FaultPlan,
    period: Duration,
    draws: SplitMix64,
    babbler: SplitMix64,
    /// The step in progress, its instant, and whether it was delivered.
    step: Option<(usize, Duration, bool)>,
    held: Vec<CanFrame>,
    late: Vec<Late>,
    bus_off: Vec<bool>,
    /// Per fault, recent potentiometer frames corrupted or not (for the
    /// density).
    recent: Vec<Vec<bool>>,
    injected: Vec<usize>,
    densest: Vec<usize>,
    deliveries: Vec<Delivery>,
}

impl<'a> Faulty<'a> {
    /// `target` behind `plan`'s frame faults, one step a `period`.
    pub fn new(target: &'a mut dyn Target, plan: &'a FaultPlan, period: Duration) -> Self {
        let per_fault = |_: &_| 0usize;
        Faulty {
            target,
            plan,
            period,
            draws: SplitMix64::new(plan.seed),
            babbler: SplitMix64::new(plan.seed ^ 0xBABB1E),
            step: None,
            held: Vec::new(),
            late: Vec::new(),
            bus_off: plan.faults.iter().map(|_| false).collect(),
            recent: plan.faults.iter().map(|_| Vec::new()).collect(),
            injected: plan.faults.iter().map(per_fault).collect(),
            densest: plan.faults.iter().map(per_fault).collect(),
            deliveries: Vec::new(),
        }
    }

    /// The potentiometer frames the last step delivered, in order (babble
    /// left out).
    pub fn deliveries(&self) -> &[Delivery] {
        &self.deliveries
    }

    /// Whether fault `f` holds the controller's transport bus-off now.
    pub fn bus_off(&self, f: usize) -> bool {
        self.bus_off.get(f).copied().unwrap_or(false)
    }

    /// Frames (or, for a sensor fault, nothing) each fault acted on.
    pub fn injected(&self, f: usize) -> usize {
        self.injected.get(f).copied().unwrap_or(0)
    }

    /// The most corrupted frames among 16 consecutive, per corruption fault.
    pub fn densest(&self, f: usize) -> usize {
        self.densest.get(f).copied().unwrap_or(0)
    }

    /// A new step at `at`: the bus-off windows that open or close.
    fn begin(&mut self, at: Duration) -> Result<(), TransportError> {
        let step = (at.as_secs_f64() / self.period.as_secs_f64()).round() as usize;
        self.step = Some((step, at, false));
        let t_s = at.as_secs_f64();
        for (f, fault) in self.plan.faults.iter().enumerate() {
            if !matches!(fault.kind, FaultKind::BusOff {}) {
                continue;
            }
            if fault.active(t_s) != self.bus_off[f] {
                self.bus_off[f] = fault.active(t_s);
                let event = if self.bus_off[f] {
                    TransportEvent::BusOff
                } else {
                    TransportEvent::Recovered
                };
                self.target.transport(at, event)?;
            }
        }
        Ok(())
    }

    /// The step's deliveries through the faults, on the bus.
    fn deliver(&mut self, step: usize, at: Duration) -> Result<(), TransportError> {
        let plan = self.plan;
        let t_s = at.as_secs_f64();
        let off = self.bus_off.iter().any(|&b| b);
        let mut deliveries: Vec<Delivery> = Vec::new();
        let (mut due, kept): (Vec<_>, Vec<_>) =
            self.late.drain(..).partition(|late| late.step <= step);
        self.late = kept;
        due.sort_by_key(|late| (late.delivery.sample, late.delivery.group));
        let mut overtaken_now = Vec::new();
        for late in due {
            if late.overtaken {
                overtaken_now.push(late.delivery);
            } else {
                deliveries.push(late.delivery);
            }
        }
        let delay = plan
            .faults
            .iter()
            .enumerate()
            .find_map(|(f, fault)| match fault.kind {
                FaultKind::Delay { periods } if fault.active(t_s) => {
                    Some((f, usize::from(periods)))
                }
                _ => None,
            });
        for (group, frame) in std::mem::take(&mut self.held).into_iter().enumerate() {
            let mut frame = frame;
            let mut corrupted = false;
            let mut lost = false;
            let mut copies = 1;
            let mut overtaken = false;
            for (f, fault) in plan.faults.iter().enumerate() {
                if !fault.active(t_s) {
                    continue;
                }
                match fault.kind {
                    FaultKind::Loss { probability } if self.draws.next_unit() < probability => {
                        lost = true;
                        self.injected[f] += 1;
                    }
                    FaultKind::BurstLoss {} => {
                        lost = true;
                        self.injected[f] += 1;
                    }
                    FaultKind::Duplicate { probability }
                        if self.draws.next_unit() < probability =>
                    {
                        copies = 2;
                        self.injected[f] += 1;
                    }
                    FaultKind::Reorder { probability } if self.draws.next_unit() < probability => {
                        overtaken = true;
                        self.injected[f] += 1;
                    }
                    FaultKind::Corrupt { probability, bits } => {
                        let hit = self.draws.next_unit() < probability;
                        if hit {
                            let mut bytes = [0u8; 8];
                            bytes.copy_from_slice(frame.data());
                            let mut flipped = 0u64;
                            while flipped.count_ones() < u32::from(bits) {
                                flipped |= 1 << (self.draws.next_u64() % 64);
                            }
                            let word = u64::from_le_bytes(bytes) ^ flipped;
                            if let Some(f2) = CanFrame::standard(
                                MessageKind::PotSamples(group as u8).can_id(NodeId::DEFAULT),
                                &word.to_le_bytes(),
                            ) {
                                frame = f2;
                            }
                            corrupted = true;
                            self.injected[f] += 1;
                        }
                        let recent = &mut self.recent[f];
                        recent.push(hit);
                        let window = recent.len().saturating_sub(16);
                        let dense = recent[window..].iter().filter(|&&h| h).count();
                        self.densest[f] = self.densest[f].max(dense);
                    }
                    _ => {}
                }
            }
            let delivery = Delivery {
                sample: step,
                group,
                frame,
                corrupted,
            };
            if lost || off {
                if off {
                    for (f, spec) in plan.faults.iter().enumerate() {
                        if matches!(spec.kind, FaultKind::BusOff {}) && self.bus_off[f] {
                            self.injected[f] += 1;
                        }
                    }
                }
                continue;
            }
            if let Some((f, periods)) = delay {
                self.injected[f] += 1;
                self.late.push(Late {
                    step: step + periods,
                    delivery,
                    overtaken: false,
                });
                continue;
            }
            if overtaken {
                // After the next sample's frame of its stream.
                self.late.push(Late {
                    step: step + 1,
                    delivery,
                    overtaken: true,
                });
                continue;
            }
            for _ in 0..copies {
                deliveries.push(delivery);
            }
        }
        // Overtaken frames go after this sample's: its stream's next frame
        // passed them.
        deliveries.extend(overtaken_now);
        let mut babble = Vec::new();
        for (f, fault) in plan.faults.iter().enumerate().filter(|_| !off) {
            if let FaultKind::Babble { id, per_period } = fault.kind
                && fault.active(t_s)
            {
                for _ in 0..per_period {
                    let payload = self.babbler.next_u64().to_le_bytes();
                    if let Some(frame) = CanFrame::standard(id, &payload) {
                        babble.push(frame);
                        self.injected[f] += 1;
                    }
                }
            }
        }
        self.target.advance(at)?;
        let mut babble = babble.into_iter();
        for delivery in &deliveries {
            for frame in babble.by_ref().take(4) {
                self.target.send(&frame)?;
            }
            self.target.send(&delivery.frame)?;
        }
        for frame in babble {
            self.target.send(&frame)?;
        }
        self.target.advance(at)?;
        self.deliveries = deliveries;
        Ok(())
    }
}

impl Target for Faulty<'_> {
    fn name(&self) -> &'static str {
        self.target.name()
    }

    /// Before the first step, straight to the controller (the run's
    /// set-up); within a step, the sample's frames, held back until the
    /// step's second `advance`.
    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        match self.step {
            None => self.target.send(frame),
            Some(_) => {
                self.held.push(*frame);
                Ok(())
            }
        }
    }

    /// The first call at an instant begins its step; the second delivers
    /// it; any further one only lets the controller run.
    fn advance(&mut self, at: Duration) -> Result<(), TransportError> {
        match self.step {
            Some((step, now, false)) if now == at => {
                self.step = Some((step, at, true));
                self.deliver(step, at)
            }
            Some((_, now, true)) if now == at => self.target.advance(at),
            _ => self.begin(at),
        }
    }

    fn sending_at(&mut self, at: Duration) {
        self.target.sending_at(at);
    }

    fn receive(&mut self, wait: Duration) -> Result<Option<CanFrame>, TransportError> {
        self.target.receive(wait)
    }

    fn response_timeout(&self) -> Duration {
        self.target.response_timeout()
    }

    fn transport(&mut self, at: Duration, event: TransportEvent) -> Result<(), TransportError> {
        self.target.transport(at, event)
    }
}
