//! Settings on the bus: each `SettingRequest` answered by one
//! `SettingResponse`; written values applied at once where safe, after the
//! grasp or plan in progress, or at the next boot; a save handed to the
//! board's store with the calibration, its outcome answered when the board
//! reports it.

use super::Controller;
use super::outbox::Outbox;
use crate::acquisition::CalibrationRecord;
use crate::settings::{self, Settings};
use crate::wire::{SettingEffect, SettingOp, SettingRequest, SettingResponse, SettingStatus};

impl Controller {
    pub(super) fn setting_request<const N: usize>(
        &mut self,
        request: &SettingRequest,
        outbox: &mut Outbox<N>,
    ) {
        let mut key = request.key;
        let status = match request.op {
            SettingOp::Read => self.known(key),
            SettingOp::Write => match self.settings.set(key, request.value) {
                Ok(()) => {
                    self.settings_pending = true;
                    self.apply_settings();
                    SettingStatus::Ok
                }
                Err(status) => status,
            },
            SettingOp::Next => match settings::next_key(Some(key)) {
                Some(next) => {
                    key = next;
                    SettingStatus::Ok
                }
                None => SettingStatus::UnknownKey,
            },
            SettingOp::Defaults => {
                self.settings = Settings::defaults();
                self.settings_pending = true;
                self.apply_settings();
                SettingStatus::Ok
            }
            SettingOp::Save => {
                self.pending_save = Some(CalibrationRecord {
                    calibration: self.config.calibration,
                    settings: self.settings,
                });
                // Answered when the board says how the store took it.
                self.save_answer_owed = true;
                return;
            }
        };
        self.answer_setting(request.op, status, key, outbox);
    }

    /// `Ok` for a known key.
    fn known(&self, key: u8) -> SettingStatus {
        if settings::setting_info(key).is_some() {
            SettingStatus::Ok
        } else {
            SettingStatus::UnknownKey
        }
    }

    fn answer_setting<const N: usize>(
        &mut self,
        op: SettingOp,
        status: SettingStatus,
        key: u8,
        outbox: &mut Outbox<N>,
    ) {
        let value = match op {
            SettingOp::Save | SettingOp::Defaults => None,
            _ => self.settings.get(key),
        };
        let effect = match value {
            Some(value) if Settings::of(&self.config).get(key) != Some(value) => {
                match settings::setting_info(key).map(|info| info.effect) {
                    Some(SettingEffect::NextBoot) => SettingEffect::NextBoot,
                    _ => SettingEffect::AfterGrasp,
                }
            }
            _ => SettingEffect::Now,
        };
        let response = SettingResponse {
            status,
            op,
            effect,
            key,
            value: value.unwrap_or(0),
        };
        self.send(&response.into(), outbox);
    }

    /// The board wrote (or failed to write) the record of a save: a save
    /// asked by a `SettingRequest` is answered now. Boards call it after
    /// every [`Controller::take_pending_save`].
    pub fn save_done<const N: usize>(&mut self, stored: bool, outbox: &mut Outbox<N>) {
        if core::mem::take(&mut self.save_answer_owed) {
            let status = if stored {
                SettingStatus::Ok
            } else {
                SettingStatus::StoreFailed
            };
            self.answer_setting(SettingOp::Save, status, 0, outbox);
        }
    }

    /// The settings in use and written, as a store would keep them.
    pub const fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Applies the written settings that take effect now or after a grasp,
    /// unless a grasp or a plan is in progress (then the next call after it
    /// ends does). Node ID, bit rate and the counter tolerance wait for the
    /// next boot.
    pub(super) fn apply_settings(&mut self) {
        if !self.settings_pending || self.grasp_or_plan_in_progress() {
            return;
        }
        self.settings_pending = false;
        #[cfg(feature = "tracking")]
        let hand_changed = self
            .settings
            .differ(&Settings::of(&self.config), SettingEffect::AfterGrasp);
        self.settings.apply(
            &mut self.config,
            &[SettingEffect::Now, SettingEffect::AfterGrasp],
        );
        #[cfg(feature = "tracking")]
        if hand_changed
            && let (Some(session), Some(config)) = (self.grasp.as_mut(), self.config.grasp)
        {
            session.reconfigure(config);
        }
    }

    /// True while an object is grasped or tracked, or a plan is computed or
    /// streamed.
    fn grasp_or_plan_in_progress(&self) -> bool {
        #[cfg(feature = "tracking")]
        if self.grasp.as_ref().is_some_and(|session| session.busy()) {
            return true;
        }
        self.mode.planning(self.config.profile_period)
    }
}
