//! The cost probes of [`crate::wire::CostAction::Probe`]: one stage run on
//! fixed, representative input, each call metered on its own.
//!
//! The stages that the control loop runs on its live data (tracking,
//! recognition, planning, the steps) are metered where they run; the
//! probes cover the small per-frame and per-finger kernels, whose cost the
//! bench reports per call: decoding and encoding a frame, calibrating a
//! complete sample, the forward kinematics of an LMS finger, and the
//! joints and tip of one wrap-model finger, exactly and from the surrogate.
//! Inputs vary from call to call (counters, angles, radii) so that no call
//! repeats the previous one's work.

use super::Controller;
use crate::acquisition::PlausibilityMonitor;
use crate::cost::Stage;
use crate::e2e::AliveCounter;
#[cfg(feature = "profile")]
use crate::joint_model::FingerSurrogate;
use crate::wire::{Decoder, Encoder, JointCommand, Message, PotSamples};
use core::hint::black_box;

/// Runs `stage` `repetitions` times and records every call. Stages that
/// are not probes, or a controller without the model a probe needs,
/// record nothing.
pub(super) fn run(controller: &mut Controller, stage: Stage, repetitions: u16) {
    let count = usize::from(repetitions);
    match stage {
        Stage::Decode => {
            let mut decoder =
                Decoder::new(controller.config.node, controller.config.max_counter_delta);
            for k in 0..count {
                let counts = [(k % 4096) as u16, 1000, 2000, 3000];
                let message = Message::from(PotSamples::saturating(0, counts));
                let frame = message.emit(
                    controller.config.node,
                    AliveCounter::from_low_nibble(k as u8),
                );
                let mark = controller.meter.start();
                black_box(decoder.decode(black_box(&frame))).ok();
                controller.meter.stop(Stage::Decode, mark);
            }
        }
        Stage::Encode => {
            let mut encoder = Encoder::new_const(controller.config.node);
            for k in 0..count {
                let angles = [crate::posture::JointAngle::from_millidegrees(k as i32); 4];
                let Some(command) = JointCommand::from_angles(1, false, angles) else {
                    continue;
                };
                let message = Message::from(command);
                let mark = controller.meter.start();
                black_box(encoder.encode(black_box(&message)));
                controller.meter.stop(Stage::Encode, mark);
            }
        }
        Stage::Calibration => {
            let mut monitor = PlausibilityMonitor::new();
            for k in 0..count {
                let counts: [u16; 16] = core::array::from_fn(|c| (1500 + 37 * c + k % 64) as u16);
                let mark = controller.meter.start();
                let angles = controller
                    .config
                    .calibration
                    .posture(black_box(&counts))
                    .channels();
                black_box(monitor.check(&counts, &angles, &controller.config.limits));
                controller.meter.stop(Stage::Calibration, mark);
            }
        }
        #[cfg(feature = "tracking")]
        Stage::Kinematics => {
            let Some(grasp) = controller.config.grasp else {
                return;
            };
            let [_, index, _] = grasp.fingers;
            for k in 0..count {
                let t = (k % 100) as f32 * 0.01;
                let q = [0.1 * t, 0.2 + t, 0.3 + 0.5 * t, 0.2 + 0.4 * t];
                let mark = controller.meter.start();
                black_box(index.fingertip_frame(black_box(q)));
                controller.meter.stop(Stage::Kinematics, mark);
            }
        }
        #[cfg(feature = "profile")]
        Stage::JointModel | Stage::Surrogate => {
            let Some(finger) = controller
                .config
                .hand
                .and_then(|h| h.fingers.get(1).copied())
            else {
                return;
            };
            let (lo, hi) = (finger.interval().min + 10.0, 240.0);
            let surrogate = if stage == Stage::Surrogate {
                match FingerSurrogate::fit(&finger, lo, hi) {
                    Ok(s) => Some(s),
                    Err(_) => return,
                }
            } else {
                None
            };
            for k in 0..count {
                let r = lo + (hi - lo) * (k % 101) as f32 / 100.0;
                let mark = controller.meter.start();
                match &surrogate {
                    Some(s) => {
                        black_box(s.eval(black_box(r))).ok();
                    }
                    None => {
                        black_box(finger.posture(black_box(r))).ok();
                    }
                }
                controller.meter.stop(stage, mark);
            }
        }
        _ => {}
    }
}
