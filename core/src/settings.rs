//! The settings a user changes over the bus without reflashing, and the
//! store keeps with the calibration.
//!
//! Each setting is an `i32` in a stated unit, with a key (one byte, the
//! wire's), a range and when a new value takes effect ([`SettingEffect`]):
//!
//! | keys | setting | unit | range | takes effect |
//! |---|---|---|---|---|
//! | `0x01` | node ID | | 1-7 | next boot |
//! | `0x02` | CAN bit rate | kbit/s | 125, 250, 500, 1000 | next boot |
//! | `0x03` | counter steps tolerated between two frames of a stream | | 1-8 | next boot |
//! | `0x10` | input timeout | ms | 20-2000 | now |
//! | `0x11` | hold period | ms | 10-1000 | now |
//! | `0x12` | heartbeat period | ms | 10-10000 | now |
//! | `0x20` | plausibility: rail margin | counts | 0-512 | now |
//! | `0x21` | plausibility: samples on one code before a channel is stuck | | 2-5000 | now |
//! | `0x22`-`0x24` | the way back: velocity, acceleration, jerk | deg/s, deg/s², deg/s³ | 1-10⁴, 1-10⁶, 1-10⁸ | now |
//! | `0x30 + c` | channel c's lowest plausible angle | mdeg | -180000-180000, below the highest | now |
//! | `0x40 + c` | channel c's highest plausible angle | mdeg | -180000-180000, above the lowest | now |
//! | `0x50 + c` | channel c's angle in the calibration jig's second pose (default: `Jig::GRASP`) | mdeg | -180000-180000 | now (the next calibration computed) |
//! | `0x80 + 8f + i` | tracking hand, finger f (thumb, index, middle): base x, y, z (µm, ±300000), base rotation γ (mdeg, ±180000), phalanx lengths 1-3 (µm, 1000-150000), fingertip radius (µm, 1000-30000) | | | after the grasp |
//! | `0xC0 + 8f + i` | the wrap-model hand of profile mode, finger f (thumb, index, middle, ring): `t0`-`t3` (µm, 0-50000), `L1`-`L3` (µm, 1000-150000), each finger one eq. 8/9 can close | | | next boot |
//! | `0xE0`-`0xE3` | the wrap-model hand's rest radius (µm, 10000-2000000) and MCP, PIP, DIP onset delays (ms, 0-5000) | | | next boot |
//! | `0xA0`-`0xB2` | the planner's hand (Table I): `a0` (µm, 1000-200000), `a1`-`a3` (µm, 1000-150000), `t0`-`t3` (µm, 0-50000), each finger's MCP offset along and across the palm (µm, ±100000), the MCP limit (mdeg, 1000-135000), its extension (mdeg, 0-45000), the PIP limit (mdeg, 1000-135000) | | | after the plan |
//!
//! "Now" is at once, unless a grasp is tracked or a plan is computed or
//! streamed: then, as for the hand, when it ends (never in the middle of
//! one). "Next boot" settings are read from the store at start: save them.
//!
//! [`Settings::of`] reads a configuration into settings, and
//! [`Settings::apply`] writes into a configuration only the settings that
//! differ from what it holds, so the defaults change nothing, to the bit
//! (the `f32` fields are not all whole micrometres).

use crate::controller::ControllerConfig;
use crate::posture::JointAngle;
use crate::time::Duration;
use crate::wire::{CHANNELS, NodeId, SettingEffect, SettingStatus};

/// Fingers of the tracking hand that are settings (thumb, index, middle).
const HAND_FINGERS: usize = 3;
/// Settings per finger of the tracking hand.
const PER_FINGER: usize = 8;

/// Settings of the planner's hand (Table I's fields).
const PLANNER_FIELDS: usize = 19;
/// Fingers of the wrap-model hand (thumb, index, middle, ring).
const WRAP_FINGERS: usize = 4;
/// Settings per finger of the wrap-model hand: `t0`-`t3`, `L1`-`L3`.
const WRAP_PER_FINGER: usize = 7;
/// The wrap-model hand's rest radius and three onset delays.
const WRAP_HAND_FIELDS: usize = 4;

/// Number of settings.
pub const COUNT: usize = 11
    + 3 * CHANNELS
    + HAND_FINGERS * PER_FINGER
    + PLANNER_FIELDS
    + WRAP_FINGERS * WRAP_PER_FINGER
    + WRAP_HAND_FIELDS;

/// The rates the bit-rate setting takes, in kbit/s.
pub const BITRATES_KBIT: [i32; 4] = [125, 250, 500, 1000];

/// One setting's key, range and effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SettingInfo {
    /// The key on the wire.
    pub key: u8,
    /// The smallest value.
    pub min: i32,
    /// The largest value.
    pub max: i32,
    /// When a new value takes effect.
    pub effect: SettingEffect,
}

const fn info(key: u8, min: i32, max: i32, effect: SettingEffect) -> SettingInfo {
    SettingInfo {
        key,
        min,
        max,
        effect,
    }
}

/// Every setting, by key.
#[allow(
    clippy::indexing_slicing,
    reason = "evaluated at compile time: an index out of range fails the build"
)]
pub const TABLE: [SettingInfo; COUNT] = {
    use SettingEffect::{AfterGrasp, NextBoot, Now};
    let mut table = [info(0, 0, 0, Now); COUNT];
    let scalars = [
        info(0x01, 1, 7, NextBoot),
        info(0x02, 125, 1000, NextBoot),
        info(0x03, 1, 8, NextBoot),
        info(0x10, 20, 2000, Now),
        info(0x11, 10, 1000, Now),
        info(0x12, 10, 10_000, Now),
        info(0x20, 0, 512, Now),
        info(0x21, 2, 5000, Now),
        info(0x22, 1, 10_000, Now),
        info(0x23, 1, 1_000_000, Now),
        info(0x24, 1, 100_000_000, Now),
    ];
    let mut i = 0;
    while i < scalars.len() {
        table[i] = scalars[i];
        i += 1;
    }
    let mut channel = 0;
    while channel < CHANNELS {
        table[i] = info(0x30 + channel as u8, -180_000, 180_000, Now);
        table[i + 1] = info(0x40 + channel as u8, -180_000, 180_000, Now);
        table[i + 2] = info(0x50 + channel as u8, -180_000, 180_000, Now);
        i += 3;
        channel += 1;
    }
    let mut finger = 0;
    while finger < HAND_FINGERS {
        let base = 0x80 + (finger * PER_FINGER) as u8;
        let ranges = [
            (-300_000, 300_000),
            (-300_000, 300_000),
            (-300_000, 300_000),
            (-180_000, 180_000),
            (1_000, 150_000),
            (1_000, 150_000),
            (1_000, 150_000),
            (1_000, 30_000),
        ];
        let mut field = 0;
        while field < PER_FINGER {
            let (min, max) = ranges[field];
            table[i] = info(base + field as u8, min, max, AfterGrasp);
            i += 1;
            field += 1;
        }
        finger += 1;
    }
    // The planner's hand: a0, a1-a3, t0-t3 (um), the MCP offsets along
    // and across the palm (um), the MCP limit and extension and the PIP
    // limit (mdeg).
    let planner = [
        (1_000, 200_000),
        (1_000, 150_000),
        (1_000, 150_000),
        (1_000, 150_000),
        (0, 50_000),
        (0, 50_000),
        (0, 50_000),
        (0, 50_000),
        (-100_000, 100_000),
        (-100_000, 100_000),
        (-100_000, 100_000),
        (-100_000, 100_000),
        (-100_000, 100_000),
        (-100_000, 100_000),
        (-100_000, 100_000),
        (-100_000, 100_000),
        (1_000, 135_000),
        (0, 45_000),
        (1_000, 135_000),
    ];
    let mut field = 0;
    while field < PLANNER_FIELDS {
        let (min, max) = planner[field];
        table[i] = info(0xA0 + field as u8, min, max, AfterGrasp);
        i += 1;
        field += 1;
    }
    // The wrap-model hand of profile mode (seed 000): per finger t0-t3
    // (um, 0-50000) and L1-L3 (um, 1000-150000); the rest radius (um) and
    // the MCP, PIP and DIP onset delays (ms). Read at start: a profile's
    // motion never changes hand in its middle.
    let mut finger = 0;
    while finger < WRAP_FINGERS {
        let base = 0xC0 + (finger * PER_FINGER) as u8;
        let mut field = 0;
        while field < WRAP_PER_FINGER {
            let (min, max) = if field < 4 {
                (0, 50_000)
            } else {
                (1_000, 150_000)
            };
            table[i] = info(base + field as u8, min, max, NextBoot);
            i += 1;
            field += 1;
        }
        finger += 1;
    }
    table[i] = info(0xE0, 10_000, 2_000_000, NextBoot);
    table[i + 1] = info(0xE1, 0, 5_000, NextBoot);
    table[i + 2] = info(0xE2, 0, 5_000, NextBoot);
    table[i + 3] = info(0xE3, 0, 5_000, NextBoot);
    table
};

/// The position of `key` in [`TABLE`].
fn index_of(key: u8) -> Option<usize> {
    TABLE.iter().position(|info| info.key == key)
}

/// The setting with `key`, if any.
pub fn setting_info(key: u8) -> Option<&'static SettingInfo> {
    TABLE.iter().find(|info| info.key == key)
}

/// The first setting whose key is above `key`.
pub fn next_key(key: Option<u8>) -> Option<u8> {
    TABLE
        .iter()
        .map(|info| info.key)
        .filter(|&k| key.is_none_or(|after| k > after))
        .min()
}

/// Every setting's value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Settings {
    values: [i32; COUNT],
}

/// Whole units of `scale` in `value` (`f32` to the nearest, saturating).
fn fixed(value: f32, scale: f32) -> i32 {
    let scaled = value * scale;
    let rounded = if scaled >= 0.0 {
        scaled + 0.5
    } else {
        scaled - 0.5
    };
    rounded as i32
}

/// Milliseconds of a duration, saturating.
fn millis(duration: Duration) -> i32 {
    i32::try_from(duration.total_micros() / 1000).unwrap_or(i32::MAX)
}

/// Millidegrees per radian.
#[cfg(any(feature = "tracking", feature = "planner"))]
const MDEG_PER_RAD: f32 = 180_000.0 / core::f32::consts::PI;

impl Settings {
    /// The settings `config` holds.
    #[inline(never)]
    pub fn of(config: &ControllerConfig) -> Self {
        let mut values = [0; COUNT];
        for (slot, info) in values.iter_mut().zip(&TABLE) {
            *slot = held(config, info.key);
        }
        Settings { values }
    }

    /// The defaults: those of [`ControllerConfig::default`].
    #[inline(never)]
    pub fn defaults() -> Self {
        Self::of(&ControllerConfig::default())
    }

    /// The value of `key`, if it is a setting.
    #[inline(never)]
    pub fn get(&self, key: u8) -> Option<i32> {
        index_of(key).and_then(|i| self.values.get(i).copied())
    }

    /// Sets `key` to `value` if it is in range and consistent with the
    /// others; otherwise nothing changes and the status says why.
    #[inline(never)]
    pub fn set(&mut self, key: u8, value: i32) -> Result<(), SettingStatus> {
        let before = self.get(key).ok_or(SettingStatus::UnknownKey)?;
        self.set_in_range(key, value)?;
        if !self.consistent() {
            self.set_in_range(key, before)?;
            return Err(SettingStatus::Inconsistent);
        }
        Ok(())
    }

    /// Sets `key` to `value` if it is in its range, whatever the others:
    /// a record's settings are read one by one and checked as a whole
    /// ([`Settings::consistent`]) at the end.
    pub fn set_in_range(&mut self, key: u8, value: i32) -> Result<(), SettingStatus> {
        let index = index_of(key).ok_or(SettingStatus::UnknownKey)?;
        let info = TABLE.get(index).ok_or(SettingStatus::UnknownKey)?;
        if value < info.min || value > info.max {
            return Err(SettingStatus::OutOfRange);
        }
        if key == 0x02 && !BITRATES_KBIT.contains(&value) {
            return Err(SettingStatus::OutOfRange);
        }
        if let Some(slot) = self.values.get_mut(index) {
            *slot = value;
        }
        Ok(())
    }

    /// True when the settings agree with each other: each channel's lowest
    /// angle below its highest, each finger of the wrap-model hand one the
    /// model takes (eq. 8 and 9 need lengths and thicknesses it can close).
    pub fn consistent(&self) -> bool {
        let ranges = (0..CHANNELS as u8).all(|c| {
            matches!((self.get(0x30 + c), self.get(0x40 + c)), (Some(low), Some(high)) if low < high)
        });
        ranges && (0..WRAP_FINGERS as u8).all(|f| self.wrap_finger(f).is_some())
    }

    /// Finger `finger` of the wrap-model hand from the settings, if the
    /// model takes it (`None` without the `profile` feature: nothing to
    /// check).
    #[cfg(feature = "profile")]
    fn wrap_finger(&self, finger: u8) -> Option<crate::joint_model::WrapFinger<f32>> {
        use crate::joint_model::{Bend, Phalanges, WrapFinger};
        let base = 0xC0 + finger * PER_FINGER as u8;
        let um = |i: u8| self.get(base + i).map(|v| v as f32 / 1000.0);
        let phalanges = Phalanges {
            thickness: [um(0)?, um(1)?, um(2)?, um(3)?],
            length: [um(4)?, um(5)?, um(6)?],
        };
        let bend = if finger == 0 {
            Bend::Mirrored
        } else {
            Bend::Flexion
        };
        WrapFinger::new(phalanges, bend).ok()
    }

    #[cfg(not(feature = "profile"))]
    fn wrap_finger(&self, _finger: u8) -> Option<()> {
        Some(())
    }

    /// The node ID.
    pub fn node(&self) -> NodeId {
        self.get(0x01)
            .and_then(|n| u8::try_from(n).ok())
            .and_then(NodeId::new)
            .unwrap_or(NodeId::DEFAULT)
    }

    /// The CAN bit rate, bit/s.
    pub fn bitrate(&self) -> u32 {
        self.get(0x02)
            .and_then(|k| u32::try_from(k).ok())
            .map_or(500_000, |k| k * 1000)
    }

    /// True when some setting of `effect` differs between `self` and
    /// `other`.
    pub fn differ(&self, other: &Settings, effect: SettingEffect) -> bool {
        TABLE
            .iter()
            .zip(self.values.iter().zip(&other.values))
            .any(|(info, (a, b))| info.effect == effect && a != b)
    }

    /// Writes into `config` the settings of the given effects that differ
    /// from what it holds (so applying the settings `config` holds changes
    /// nothing).
    #[inline(never)]
    pub fn apply(&self, config: &mut ControllerConfig, effects: &[SettingEffect]) {
        for (info, &value) in TABLE.iter().zip(&self.values) {
            if effects.contains(&info.effect) && value != held(config, info.key) {
                apply_one(config, info.key, value);
            }
        }
        // A wrap-model finger is built from its seven settings at once.
        #[cfg(feature = "profile")]
        if effects.contains(&SettingEffect::NextBoot)
            && let Some(hand) = config.hand.as_mut()
        {
            for (f, slot) in (0u8..).zip(hand.fingers.iter_mut()) {
                let base = 0xC0 + f * PER_FINGER as u8;
                let moved = (0..WRAP_PER_FINGER as u8)
                    .any(|i| self.get(base + i) != Some(held_wrap(slot, i)));
                if moved && let Some(finger) = self.wrap_finger(f) {
                    *slot = finger;
                }
            }
        }
    }
}

/// The value of setting `key` that `config` holds. A model the
/// configuration does not have (`None`) holds its built-in hand's values,
/// a model the build leaves out the lowest of each range: in range, and
/// consistent, so that a record of such a controller reads back (0 for no
/// setting).
fn held(config: &ControllerConfig, key: u8) -> i32 {
    match key {
        0x01 => i32::from(config.node.get()),
        0x02 => i32::from(config.bitrate_kbit),
        0x03 => i32::from(config.max_counter_delta),
        0x10 => millis(config.input_timeout),
        0x11 => millis(config.hold_period),
        0x12 => millis(config.heartbeat_period),
        0x20 => i32::from(config.limits.rail_margin),
        0x21 => i32::from(config.limits.stuck_samples),
        0x22 => fixed(config.return_limits.max_velocity, 1.0),
        0x23 => fixed(config.return_limits.max_acceleration, 1.0),
        0x24 => fixed(config.return_limits.max_jerk, 1.0),
        0x30..=0x3F => config
            .limits
            .joint_range
            .get(usize::from(key - 0x30))
            .map_or(0, |range| range.0.millidegrees()),
        0x40..=0x4F => config
            .limits
            .joint_range
            .get(usize::from(key - 0x40))
            .map_or(0, |range| range.1.millidegrees()),
        0x50..=0x5F => config
            .jig
            .pose_b
            .get(usize::from(key - 0x50))
            .map_or(0, |angle| angle.millidegrees()),
        #[cfg(feature = "tracking")]
        0x80..=0x97 => match &config.grasp {
            Some(grasp) => held_tracking(grasp, key),
            None => held_tracking(&crate::controller::GraspConfig::average_adult(), key),
        },
        #[cfg(feature = "planner")]
        0xA0..=0xB2 => {
            let mut hand = config
                .planner
                .map_or_else(crate::planner::PlannerHand::table_i, |planner| planner.hand);
            planner_slot(&mut hand, key - 0xA0).map_or(0, |(value, scale)| fixed(*value, scale))
        }
        #[cfg(feature = "profile")]
        0xC0..=0xE3 => match &config.hand {
            Some(hand) => held_wrap_hand(hand, key),
            None => crate::joint_model::WrapHandModel::case_study().map_or_else(
                |_| setting_info(key).map_or(0, |info| info.min),
                |hand| held_wrap_hand(&hand, key),
            ),
        },
        _ => setting_info(key).map_or(0, |info| info.min),
    }
}

/// Setting `key` (`0x80`-`0x97`) of the tracking hand.
#[cfg(feature = "tracking")]
fn held_tracking(grasp: &crate::controller::GraspConfig, key: u8) -> i32 {
    let offset = usize::from(key.wrapping_sub(0x80));
    let Some(finger) = grasp.fingers.get(offset / PER_FINGER) else {
        return 0;
    };
    let [l1, l2, l3] = finger.lengths;
    match offset % PER_FINGER {
        0 => fixed(finger.base.x, 1000.0),
        1 => fixed(finger.base.y, 1000.0),
        2 => fixed(finger.base.z, 1000.0),
        3 => fixed(finger.gamma, MDEG_PER_RAD),
        4 => fixed(l1, 1000.0),
        5 => fixed(l2, 1000.0),
        6 => fixed(l3, 1000.0),
        _ => fixed(finger.fingertip_radius, 1000.0),
    }
}

/// Setting `key` (`0xC0`-`0xE3`) of the wrap-model hand.
#[cfg(feature = "profile")]
fn held_wrap_hand(hand: &crate::joint_model::WrapHandModel<f32>, key: u8) -> i32 {
    match key {
        0xE0 => fixed(hand.r_rest, 1000.0),
        0xE1..=0xE3 => hand
            .delays
            .get(usize::from(key - 0xE1))
            .map_or(0, |d| millis(*d)),
        _ => {
            let offset = usize::from(key.wrapping_sub(0xC0));
            hand.fingers
                .get(offset / PER_FINGER)
                .map_or(0, |finger| held_wrap(finger, (offset % PER_FINGER) as u8))
        }
    }
}

/// Field `field` (0 to 18, in the table's order) of the planner's hand and
/// its unit's scale from the model's (mm to um, radians to mdeg).
#[cfg(feature = "planner")]
fn planner_slot(hand: &mut crate::planner::PlannerHand<f32>, field: u8) -> Option<(&mut f32, f32)> {
    const UM: f32 = 1000.0;
    let field = usize::from(field);
    Some(match field {
        0 => (&mut hand.palm, UM),
        1..=3 => (hand.links.get_mut(field - 1)?, UM),
        4..=7 => (hand.thickness.get_mut(field - 4)?, UM),
        8..=11 => (hand.mcp_offsets.get_mut(field - 8)?.get_mut(0)?, UM),
        12..=15 => (hand.mcp_offsets.get_mut(field - 12)?.get_mut(1)?, UM),
        16 => (&mut hand.mcp_limit, MDEG_PER_RAD),
        17 => (&mut hand.mcp_extension, MDEG_PER_RAD),
        18 => (&mut hand.pip_limit, MDEG_PER_RAD),
        _ => return None,
    })
}

/// Field `field` (t0-t3, L1-L3) of a wrap-model finger, in um.
#[cfg(feature = "profile")]
fn held_wrap(finger: &crate::joint_model::WrapFinger<f32>, field: u8) -> i32 {
    let p = finger.phalanges();
    let field = usize::from(field);
    let mm = if field < 4 {
        p.thickness.get(field)
    } else {
        p.length.get(field - 4)
    };
    mm.map_or(0, |v| fixed(*v, 1000.0))
}

/// Writes one in-range setting into `config` (a wrap-model finger's are
/// written whole by [`Settings::apply`]).
#[inline(never)]
fn apply_one(config: &mut ControllerConfig, key: u8, value: i32) {
    let ms = |v: i32| Duration::from_millis(u64::try_from(v).unwrap_or(0));
    let small = |v: i32| u16::try_from(v).unwrap_or(0);
    match key {
        0x01 => {
            if let Some(node) = u8::try_from(value).ok().and_then(NodeId::new) {
                config.node = node;
            }
        }
        0x02 => config.bitrate_kbit = u16::try_from(value).unwrap_or(500),
        0x03 => config.max_counter_delta = u8::try_from(value).unwrap_or(1),
        0x10 => config.input_timeout = ms(value),
        0x11 => config.hold_period = ms(value),
        0x12 => config.heartbeat_period = ms(value),
        0x20 => config.limits.rail_margin = small(value),
        0x21 => config.limits.stuck_samples = small(value),
        0x22 => config.return_limits.max_velocity = value as f32,
        0x23 => config.return_limits.max_acceleration = value as f32,
        0x24 => config.return_limits.max_jerk = value as f32,
        0x30..=0x3F => {
            if let Some(range) = config.limits.joint_range.get_mut(usize::from(key - 0x30)) {
                range.0 = JointAngle::from_millidegrees(value);
            }
        }
        0x40..=0x4F => {
            if let Some(range) = config.limits.joint_range.get_mut(usize::from(key - 0x40)) {
                range.1 = JointAngle::from_millidegrees(value);
            }
        }
        0x50..=0x5F => {
            if let Some(angle) = config.jig.pose_b.get_mut(usize::from(key - 0x50)) {
                *angle = JointAngle::from_millidegrees(value);
            }
        }
        #[cfg(feature = "tracking")]
        0x80..=0x97 => {
            let offset = usize::from(key - 0x80);
            let Some(finger) = config
                .grasp
                .as_mut()
                .and_then(|grasp| grasp.fingers.get_mut(offset / PER_FINGER))
            else {
                return;
            };
            let mm = value as f32 / 1000.0;
            match offset % PER_FINGER {
                0 => finger.base.x = mm,
                1 => finger.base.y = mm,
                2 => finger.base.z = mm,
                3 => finger.gamma = value as f32 / MDEG_PER_RAD,
                4 => finger.lengths[0] = mm,
                5 => finger.lengths[1] = mm,
                6 => finger.lengths[2] = mm,
                _ => finger.fingertip_radius = mm,
            }
        }
        #[cfg(feature = "profile")]
        0xE0 => {
            if let Some(hand) = config.hand.as_mut() {
                hand.r_rest = value as f32 / 1000.0;
            }
        }
        #[cfg(feature = "profile")]
        0xE1..=0xE3 => {
            if let Some(delay) = config
                .hand
                .as_mut()
                .and_then(|hand| hand.delays.get_mut(usize::from(key - 0xE1)))
            {
                *delay = Duration::from_millis(u64::try_from(value).unwrap_or(0));
            }
        }
        #[cfg(feature = "planner")]
        0xA0..=0xB2 => {
            if let Some((slot, scale)) = config
                .planner
                .as_mut()
                .and_then(|planner| planner_slot(&mut planner.hand, key - 0xA0))
            {
                *slot = value as f32 / scale;
            }
        }
        _ => {}
    }
}

/// A setting's name, its index (channel or finger) where it has one, and
/// its unit: for tools and documents (not linked by the firmware).
pub fn describe(key: u8) -> Option<(&'static str, Option<u8>, &'static str)> {
    const FINGER_FIELDS: [(&str, &str); PER_FINGER] = [
        ("hand-base-x", "um"),
        ("hand-base-y", "um"),
        ("hand-base-z", "um"),
        ("hand-base-gamma", "mdeg"),
        ("hand-length-1", "um"),
        ("hand-length-2", "um"),
        ("hand-length-3", "um"),
        ("hand-tip-radius", "um"),
    ];
    Some(match key {
        0x01 => ("node-id", None, ""),
        0x02 => ("bitrate", None, "kbit/s"),
        0x03 => ("max-counter-delta", None, ""),
        0x10 => ("input-timeout", None, "ms"),
        0x11 => ("hold-period", None, "ms"),
        0x12 => ("heartbeat-period", None, "ms"),
        0x20 => ("rail-margin", None, "counts"),
        0x21 => ("stuck-samples", None, ""),
        0x22 => ("return-velocity", None, "deg/s"),
        0x23 => ("return-acceleration", None, "deg/s2"),
        0x24 => ("return-jerk", None, "deg/s3"),
        0x30..=0x3F => ("joint-min", Some(key - 0x30), "mdeg"),
        0x40..=0x4F => ("joint-max", Some(key - 0x40), "mdeg"),
        0x50..=0x5F => ("jig-angle", Some(key - 0x50), "mdeg"),
        0x80..=0x97 => {
            let offset = usize::from(key - 0x80);
            let (name, unit) = FINGER_FIELDS.get(offset % PER_FINGER)?;
            (name, Some((offset / PER_FINGER) as u8), unit)
        }
        0xA0 => ("planner-palm", None, "um"),
        0xA1..=0xA3 => ("planner-link", Some(key - 0xA1), "um"),
        0xA4..=0xA7 => ("planner-thickness", Some(key - 0xA4), "um"),
        0xA8..=0xAB => ("planner-mcp-along", Some(key - 0xA8), "um"),
        0xAC..=0xAF => ("planner-mcp-across", Some(key - 0xAC), "um"),
        0xB0 => ("planner-mcp-limit", None, "mdeg"),
        0xB1 => ("planner-mcp-extension", None, "mdeg"),
        0xB2 => ("planner-pip-limit", None, "mdeg"),
        0xC0..=0xDF => {
            const WRAP: [&str; WRAP_PER_FINGER] = [
                "wrap-thickness-0",
                "wrap-thickness-1",
                "wrap-thickness-2",
                "wrap-thickness-3",
                "wrap-length-1",
                "wrap-length-2",
                "wrap-length-3",
            ];
            let offset = usize::from(key - 0xC0);
            let name = WRAP.get(offset % PER_FINGER)?;
            (name, Some((offset / PER_FINGER) as u8), "um")
        }
        0xE0 => ("wrap-rest-radius", None, "um"),
        0xE1..=0xE3 => ("wrap-delay", Some(key - 0xE1), "ms"),
        _ => return None,
    })
}

/// The key of a setting by its name and index, as [`describe`] gives them.
pub fn key_of(name: &str, index: Option<u8>) -> Option<u8> {
    TABLE
        .iter()
        .map(|info| info.key)
        .find(|&key| describe(key).is_some_and(|(n, i, _)| n == name && i == index))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_is_described_once_and_found_by_its_name() {
        for info in TABLE {
            let (name, index, _) = describe(info.key).unwrap();
            assert_eq!(key_of(name, index), Some(info.key));
            assert!(info.min < info.max);
        }
        let mut keys = TABLE.map(|info| info.key);
        keys.sort_unstable();
        assert!(keys.windows(2).all(|w| w[0] != w[1]));
        assert_eq!(next_key(None), Some(0x01));
        assert_eq!(next_key(Some(0xE3)), None);
    }

    #[test]
    fn the_defaults_are_the_default_configuration_and_change_nothing() {
        let defaults = Settings::defaults();
        for info in TABLE {
            let value = defaults.get(info.key).unwrap();
            assert!(
                (info.min..=info.max).contains(&value),
                "{:?} default {value}",
                describe(info.key)
            );
        }
        let mut config = ControllerConfig::default();
        defaults.apply(
            &mut config,
            &[
                SettingEffect::Now,
                SettingEffect::AfterGrasp,
                SettingEffect::NextBoot,
            ],
        );
        assert_eq!(config, ControllerConfig::default());
    }

    #[test]
    fn a_write_is_checked_and_applied() {
        let mut settings = Settings::defaults();
        assert_eq!(settings.set(0x10, 5), Err(SettingStatus::OutOfRange));
        assert_eq!(settings.set(0x02, 300), Err(SettingStatus::OutOfRange));
        assert_eq!(settings.set(0x05, 1), Err(SettingStatus::UnknownKey));
        // Channel 1's range is -45 to 135 degrees: a floor at 140 is above it.
        assert_eq!(
            settings.set(0x31, 140_000),
            Err(SettingStatus::Inconsistent)
        );
        assert_eq!(settings, Settings::defaults());
        settings.set(0x10, 120).unwrap();
        settings.set(0x31, -30_000).unwrap();
        settings.set(0x01, 4).unwrap();
        settings.set(0x02, 250).unwrap();
        let mut config = ControllerConfig::default();
        settings.apply(&mut config, &[SettingEffect::Now]);
        assert_eq!(config.input_timeout, Duration::from_millis(120));
        assert_eq!(
            config.limits.joint_range[1].0,
            JointAngle::from_millidegrees(-30_000)
        );
        assert_eq!(
            config.node,
            NodeId::DEFAULT,
            "the node waits for the next boot"
        );
        settings.apply(&mut config, &[SettingEffect::NextBoot]);
        assert_eq!(config.node, NodeId::new(4).unwrap());
        assert_eq!(settings.bitrate(), 250_000);
        assert_eq!(Settings::of(&config), settings);
    }
}
