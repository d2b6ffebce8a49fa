//! Calibration on the bus: the two-pose capture, its result per channel,
//! the nominal calibration restored, and the record handed to the board's
//! store on `Save`.

use super::Controller;
use super::outbox::Outbox;
use crate::acquisition::{CalibrationFailure, CalibrationRecord, CaptureDone};
use crate::calibration::Calibration;
use crate::wire::{
    CalibrationAction, CalibrationCommand, CalibrationResult, FaultCode, FaultFlags, MessageKind,
};

/// The detail of `calibration-failed` for a calibration abandoned between
/// its poses ([`crate::acquisition::TwoPoseCalibrator::ABANDONED_AFTER`]).
pub const CALIBRATION_ABANDONED: u8 = 0xFE;

impl Controller {
    pub(super) fn calibration_step<const N: usize>(
        &mut self,
        command: &CalibrationCommand,
        outbox: &mut Outbox<N>,
    ) {
        match command.action {
            CalibrationAction::CaptureZero => self.calibrator.capture_zero(command.samples),
            CalibrationAction::CaptureJig => self.calibrator.capture_jig(command.samples),
            CalibrationAction::Save => {
                self.pending_save = Some(CalibrationRecord {
                    calibration: self.config.calibration,
                    settings: self.settings,
                });
            }
            CalibrationAction::RestoreNominal => {
                self.calibrator.cancel();
                self.config.calibration = Calibration::NOMINAL;
                self.report_calibration(outbox);
            }
        }
    }

    pub(super) fn finish_capture<const N: usize>(
        &mut self,
        done: CaptureDone,
        outbox: &mut Outbox<N>,
    ) {
        let failed = match done {
            CaptureDone::Zero => None,
            CaptureDone::Abandoned => Some(CALIBRATION_ABANDONED),
            CaptureDone::Calibrated(Ok(calibration)) => {
                self.config.calibration = calibration;
                self.uncalibrated = false;
                self.report_calibration(outbox);
                None
            }
            CaptureDone::Calibrated(Err(failure)) => Some(match failure {
                CalibrationFailure::NoZeroPose => 0xFF,
                CalibrationFailure::NoTravel { channel }
                | CalibrationFailure::InvalidGain { channel } => channel,
            }),
        };
        if let Some(detail) = failed {
            self.reported = self.reported.union(FaultFlags::CALIBRATION);
            self.send_fault(
                FaultCode::CalibrationFailed,
                detail,
                MessageKind::CalibrationCommand.can_id(self.config.node),
                outbox,
            );
        }
    }

    /// One [`CalibrationResult`] per channel.
    fn report_calibration<const N: usize>(&mut self, outbox: &mut Outbox<N>) {
        let channels = self.config.calibration.channels;
        for (channel, c) in (0u8..).zip(channels) {
            let gain = u32::try_from(c.gain_q16()).unwrap_or(0);
            let result = CalibrationResult {
                channel,
                applied: true,
                inverted: c.inverted(),
                saturated: gain > 0x00FF_FFFF,
                offset_sixteenths: c.offset_sixteenths(),
                gain_q16: gain.min(0x00FF_FFFF),
            };
            self.send(&result.into(), outbox);
        }
    }
}
