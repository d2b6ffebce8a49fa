//! Recordings of a run for the Rerun viewer (cargo feature `rerun`):
//! `handctl sim SCENARIO --rerun out.rrd` (or `--rerun-spawn`,
//! `--rerun-connect URL`) and `handctl monitor SOURCE`.
//!
//! Everything that comes from the bus is logged by [`View::frame`], from
//! the frames alone, decoded with the message catalogue: so a run and the
//! candump log it wrote give the same entities (`handctl monitor LOG`). What
//! only the simulator knows (the true joint angles, the true object pose,
//! the errors against them, the object's shape) is logged by the `truth`
//! methods after the run, on the same timelines. Entity paths and units are
//! in docs/view.md; they are stable.
//!
//! Timelines: `sample` (the exoskeleton sample the frame belongs to:
//! counted by its first potentiometer frame) and `time` (the run's time, s:
//! virtual time in a simulation, the log's in a monitor).

pub mod circles;
pub mod grasp;
pub mod plan;
pub mod truth;

use anyhow::{Context, Result};
use handctl_core::CanFrame;
use handctl_core::kinematics::LmsHand;
use handctl_core::wire::{Message, NodeId};
use nalgebra::Vector3;
use std::path::PathBuf;
use std::time::Duration;

/// The fingers of a joint command, in finger order.
pub const FINGERS: [&str; 4] = ["thumb", "index", "middle", "ring"];

/// Where a recording goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Sink {
    /// An `.rrd` file.
    File(PathBuf),
    /// A viewer started for it (the `rerun` program on the `PATH`).
    Spawn,
    /// A running viewer at this URL (`rerun+http://127.0.0.1:9876/proxy`).
    Connect(String),
}

/// A recording being written.
pub struct View {
    rec: rerun::RecordingStream,
    node: NodeId,
    hand: LmsHand<f64>,
    sample: i64,
    last_status: Option<(u8, u16)>,
    foreign: u64,
    /// What the frames have told of the grasp.
    grasp: grasp::GraspOnBus,
}

/// `[x, y, z]` of a vector, as Rerun takes points.
fn point(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl View {
    /// A recording named `application` into `sink`, for the controller at
    /// `node`.
    pub fn open(sink: &Sink, application: &'static str, node: NodeId) -> Result<Self> {
        let builder = rerun::RecordingStreamBuilder::new(application);
        let rec = match sink {
            Sink::File(path) => builder
                .save(path)
                .with_context(|| format!("creating the Rerun recording {}", path.display()))?,
            Sink::Spawn => builder.spawn().context(
                "starting the Rerun viewer (is `rerun` on the PATH? pip install rerun-sdk==0.36.3)",
            )?,
            Sink::Connect(url) => builder
                .connect_grpc_opts(url.as_str())
                .with_context(|| format!("connecting to the Rerun viewer at {url}"))?,
        };
        rec.log_static("hand", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        Ok(View {
            rec,
            node,
            hand: LmsHand::average_adult(),
            sample: 0,
            last_status: None,
            foreign: 0,
            grasp: grasp::GraspOnBus::default(),
        })
    }

    fn at(&self, time: Duration) {
        self.rec.set_time_sequence("sample", self.sample);
        self.rec.set_duration_secs("time", time.as_secs_f64());
    }

    /// The skeleton of `finger` (0 thumb .. 3 ring) at joint angles `q`
    /// (degrees), under `path`: the phalanges as a line strip from the base
    /// to the fingertip centre, the joints as points, the fingertip sphere.
    fn skeleton(&self, path: &str, finger: usize, q_deg: [f64; 4]) -> Result<()> {
        let Some(geometry) = self.hand.fingers.get(finger) else {
            return Ok(());
        };
        let chain = geometry.chain(q_deg.map(f64::to_radians));
        let [base, _, middle, last] = chain.pivots;
        let points = [
            point(&base),
            point(&middle),
            point(&last),
            point(&chain.origin),
        ];
        self.rec.log(path, &rerun::LineStrips3D::new([points]))?;
        self.rec.log(
            format!("{path}/joints"),
            &rerun::Points3D::new(points).with_radii([2.5]),
        )?;
        self.rec.log(
            format!("{path}/tip"),
            &rerun::Ellipsoids3D::from_centers_and_radii(
                [point(&chain.origin)],
                [geometry.fingertip_radius as f32],
            ),
        )?;
        Ok(())
    }

    /// One frame on the bus at `time`.
    pub fn frame(&mut self, time: Duration, frame: &CanFrame) -> Result<()> {
        let message = match Message::parse(frame, self.node) {
            Ok((message, _)) => message,
            Err(_) => {
                self.foreign += 1;
                self.at(time);
                self.rec
                    .log("bus/foreign", &rerun::Scalars::single(self.foreign as f64))?;
                return Ok(());
            }
        };
        if let Message::PotSamples(samples) = &message
            && samples.group() == 0
        {
            self.sample += 1;
        }
        self.at(time);
        match message {
            Message::PotSamples(samples) => {
                let group = usize::from(samples.group());
                for (i, count) in samples.counts().iter().enumerate() {
                    self.rec.log(
                        format!("exoskeleton/counts/{:02}", 4 * group + i),
                        &rerun::Scalars::single(f64::from(*count)),
                    )?;
                }
            }
            Message::JointCommand(command) => {
                let finger = usize::from(command.finger());
                let name = FINGERS.get(finger).copied().unwrap_or("finger");
                let q = command.decidegrees().map(|d| f64::from(d) / 10.0);
                if let Some(slot) = self.grasp.measured.get_mut(finger) {
                    *slot = Some(q);
                }
                self.grasp.remember(self.sample);
                for (joint, angle) in q.iter().enumerate() {
                    self.rec.log(
                        format!("joints/commanded/{name}/q{joint}"),
                        &rerun::Scalars::single(*angle),
                    )?;
                }
                self.rec.log(
                    format!("joints/held/{name}"),
                    &rerun::Scalars::single(f64::from(u8::from(command.held()))),
                )?;
                self.rec.log(
                    format!("joints/limited/{name}"),
                    &rerun::Scalars::single(f64::from(u8::from(command.limited()))),
                )?;
                self.skeleton(&format!("hand/commanded/{name}"), finger, q)?;
            }
            Message::Status(status) => {
                let mode = status.mode as u8;
                let faults = status.faults.bits();
                self.rec
                    .log("status/mode", &rerun::Scalars::single(f64::from(mode)))?;
                self.rec
                    .log("status/faults", &rerun::Scalars::single(f64::from(faults)))?;
                self.rec.log(
                    "status/samples_accepted",
                    &rerun::Scalars::single(f64::from(status.samples_accepted)),
                )?;
                self.rec.log(
                    "status/frames_rejected",
                    &rerun::Scalars::single(f64::from(status.frames_rejected)),
                )?;
                if self.last_status != Some((mode, faults)) {
                    self.rec.log(
                        "log",
                        &rerun::TextLog::new(format!(
                            "status: mode {:?}, faults {:#06x}",
                            status.mode, faults
                        ))
                        .with_level(rerun::TextLogLevel::INFO),
                    )?;
                    self.last_status = Some((mode, faults));
                }
            }
            Message::Fault(fault) => {
                self.rec.log(
                    "log",
                    &rerun::TextLog::new(format!(
                        "fault {} (source {:#05x}, detail {})",
                        fault.code.name(),
                        fault.source_id,
                        fault.detail
                    ))
                    .with_level(rerun::TextLogLevel::WARN),
                )?;
            }
            Message::GraspCommand(command) => self.grasp_command(&command),
            Message::GraspBox(size) => self.grasp_box(&size),
            Message::GraspResult(result) => self.grasp_result(&result)?,
            Message::ObjectPosition(position) => self.object_position(&position)?,
            Message::ObjectOrientation(orientation) => self.object_orientation(&orientation)?,
            Message::SolvedJoints(joints) => self.solved_joints(&joints)?,
            Message::GraspClass(class) => {
                self.rec.log(
                    "grasp/class",
                    &rerun::Scalars::single(f64::from(class.class)),
                )?;
            }
            _ => {}
        }
        Ok(())
    }

    /// The true joint angles of sample `sample` at `time` (degrees, four per
    /// finger, finger order), and their skeletons.
    pub fn truth_joints(
        &mut self,
        sample: i64,
        time: Duration,
        q_deg: [[f64; 4]; 4],
    ) -> Result<()> {
        self.rec.set_time_sequence("sample", sample);
        self.rec.set_duration_secs("time", time.as_secs_f64());
        for (finger, (name, q)) in FINGERS.iter().zip(q_deg).enumerate() {
            for (joint, angle) in q.iter().enumerate() {
                self.rec.log(
                    format!("joints/truth/{name}/q{joint}"),
                    &rerun::Scalars::single(*angle),
                )?;
            }
            self.skeleton(&format!("hand/truth/{name}"), finger, q)?;
        }
        Ok(())
    }

    /// The object's true shape under its true pose (static; the tracked
    /// one comes from the frames, at the estimated dimension).
    pub fn object_shape(&self, shape: &crate::files::grasp::Object) -> Result<()> {
        use crate::files::grasp::Object;
        let drawn = match *shape {
            Object::Cylinder { radius } => grasp::Drawn::Cylinder { radius },
            Object::Sphere { radius } => grasp::Drawn::Sphere { radius },
            Object::Parallelepiped {
                length,
                width,
                height,
            } => grasp::Drawn::Box {
                size: [length, width, height],
            },
        };
        self.log_shape(
            "hand/object/truth/shape",
            drawn,
            rerun::Color::from_unmultiplied_rgba(255, 255, 255, 60),
            true,
        )
    }

    /// The true object pose (position mm, pitch-yaw-roll degrees) at `time`,
    /// and the errors of the tracked one against it.
    pub fn truth_object(
        &mut self,
        sample: i64,
        time: Duration,
        position: [f64; 3],
        angles_deg: [f64; 3],
        position_error_mm: f64,
        orientation_error_deg: f64,
    ) -> Result<()> {
        self.rec.set_time_sequence("sample", sample);
        self.rec.set_duration_secs("time", time.as_secs_f64());
        let phi = angles_deg.map(f64::to_radians);
        self.rec.log(
            "hand/object/truth",
            &rerun::Transform3D::from_translation_mat3x3(
                position.map(|v| v as f32),
                mat3(&handctl_core::grasp::pitch_yaw_roll(phi)),
            ),
        )?;
        self.rec.log(
            "grasp/error/position_mm",
            &rerun::Scalars::single(position_error_mm),
        )?;
        self.rec.log(
            "grasp/error/orientation_deg",
            &rerun::Scalars::single(orientation_error_deg),
        )?;
        Ok(())
    }

    /// Everything logged so far written out.
    pub fn flush(&self) -> Result<()> {
        self.rec
            .flush_blocking()
            .context("writing the Rerun recording out")
    }
}

/// A 3x3 matrix for Rerun, column-major.
fn mat3(m: &nalgebra::Matrix3<f64>) -> rerun::datatypes::Mat3x3 {
    let c = |j: usize| [m[(0, j)] as f32, m[(1, j)] as f32, m[(2, j)] as f32];
    rerun::datatypes::Mat3x3::from([c(0), c(1), c(2)])
}
