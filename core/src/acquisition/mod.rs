//! The acquisition path of the exoskeleton reader (seed 003, section 2):
//! calibration by two poses, the calibration record and its store, and the
//! plausibility of every channel.
//!
//! * [`two_pose`]: the operator holds the zero pose and a known second pose
//!   on a jig; the averaged counts of each give every channel's offset, gain
//!   and sign.
//! * [`record`]: a versioned, CRC-32-protected byte image of a calibration.
//! * [`store`]: where the record lives across restarts, behind a trait.
//! * [`plausibility`]: open or shorted wipers, readings outside the joint's
//!   range, channels stuck on one code.
//! * [`window_fit`]: the object tracker's fixed-lag smoother, a quadratic
//!   over the last samples read some periods back.
//! * [`smoothing`]: an alpha-beta filter over the joint angles, the
//!   tracker's causal estimate where the window's fit is not supported.

pub mod plausibility;
pub mod record;
#[cfg(feature = "models")]
pub mod smoothing;
pub mod store;
pub mod two_pose;
#[cfg(feature = "models")]
pub mod window_fit;

pub use plausibility::{ChannelFault, PlausibilityLimits, PlausibilityMonitor};
pub use record::{CalibrationRecord, RECORD_LEN, RecordError, crc32};
#[cfg(feature = "models")]
pub use smoothing::{AlphaBeta, Smoother};
pub use store::{CalibrationStore, RamStore};
pub use two_pose::{CalibrationFailure, CaptureDone, Jig, RECOMMENDED_SAMPLES, TwoPoseCalibrator};
#[cfg(feature = "models")]
pub use window_fit::{BiasTest, WindowFit};
