//! Shared helpers of the integration tests.

use handctl_core::CanFrame;
use handctl_core::e2e::{self, AliveCounter};
use handctl_core::wire::{MessageKind, NodeId};

/// A frame of `kind` at node 1 with `payload`, CRC and counter recomputed,
/// so a test can build frames that pass the CRC but break another rule.
pub fn sealed(kind: MessageKind, counter: u8, mut payload: [u8; 8]) -> CanFrame {
    let node = NodeId::DEFAULT;
    e2e::protect(
        kind.data_id(node),
        AliveCounter::from_low_nibble(counter),
        &mut payload,
    );
    CanFrame::standard(kind.can_id(node), &payload).expect("catalogue identifiers are 11-bit")
}

/// The repository root.
pub fn repository_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The `.toml` files of a folder of the repository, sorted.
pub fn toml_files(folder: &str) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(repository_root().join(folder))
        .expect("a folder of the repository")
        .map(|entry| entry.expect("a directory entry").path())
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// True when `qemu-system-arm` runs. Where it does not, says the test is
/// skipped, unless `HANDCTL_REQUIRE_QEMU=1` (set by `.ci/run`): then panics.
pub fn qemu_available() -> bool {
    let found = std::process::Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var("HANDCTL_REQUIRE_QEMU").as_deref() != Ok("1"),
            "HANDCTL_REQUIRE_QEMU=1 but qemu-system-arm is not installed"
        );
        eprintln!("skipped: qemu-system-arm not found (apt-get install -y qemu-system-arm)");
    }
    found
}

/// Shared set-ups of the grasp tests: the three fingers of the shipped LMS
/// hand and inverse kinematics that puts them on planted contacts.
pub mod grasp {
    use super::repository_root;
    use handctl_core::kinematics::FingerGeometry;
    use handctl_core::solver::{LmOptions, solve};
    use handctl_host_sim::files::lms_hand::LmsHandFile;
    use nalgebra::{SVector, Vector3};

    /// The nominal joint angles of thumb, index and middle.
    pub fn fingers() -> [FingerGeometry<f64>; 3] {
        let hand = LmsHandFile::load(&repository_root().join("hands/lms/average-adult.toml"))
            .unwrap()
            .hand;
        [hand.fingers[0], hand.fingers[1], hand.fingers[2]]
    }

    pub const NOMINAL: [[f64; 4]; 3] = [
        [0.9, 0.4, 0.4, 0.3],
        [0.7, 0.05, 0.7, 0.5],
        [0.7, -0.05, 0.7, 0.5],
    ];

    /// Joint angles and (alpha, beta) that put `finger`'s fingertip on `point`
    /// with its normal along `-outward` (the object's outward normal there).
    pub fn place(
        finger: &FingerGeometry<f64>,
        q0: [f64; 4],
        point: Vector3<f64>,
        outward: Vector3<f64>,
    ) -> ([f64; 4], (f64, f64)) {
        let a = finger.orientation(q0);
        let d = a.transpose() * (point - finger.fingertip_origin(q0)).normalize();
        let guess = SVector::<f64, 6>::from_column_slice(&[
            q0[0],
            q0[1],
            q0[2],
            q0[3],
            d.z.asin(),
            d.y.atan2(d.x),
        ]);
        let f = |x: &SVector<f64, 6>| {
            let q = [x[0], x[1], x[2], x[3]];
            let (p, n) = finger.contact(q, x[4], x[5]);
            let (dp, dn) = (p - point, n + outward);
            SVector::<f64, 6>::from_column_slice(&[dp.x, dp.y, dp.z, dn.x, dn.y, dn.z])
        };
        let (x, report) = solve(&f, guess, &LmOptions::default()).unwrap_or_else(|e| {
            panic!(
                "the planted contact {point:?} (from {:?}) is not reachable: {e:?}",
                finger.fingertip_origin(q0)
            )
        });
        assert!(report.residual < 1e-9);
        ([x[0], x[1], x[2], x[3]], (x[4], x[5]))
    }

    /// Every finger on its contact: joint angles and fingertip coordinates.
    pub fn place_all(
        points: [Vector3<f64>; 3],
        outward: [Vector3<f64>; 3],
    ) -> ([[f64; 4]; 3], [(f64, f64); 3]) {
        let f = fingers();
        let mut q = [[0.0; 4]; 3];
        let mut contacts = [(0.0, 0.0); 3];
        for i in 0..3 {
            (q[i], contacts[i]) = place(&f[i], NOMINAL[i], points[i], outward[i]);
        }
        (q, contacts)
    }

    /// A cylinder among the nominal fingertips, its axis normal to their
    /// plane, 3 mm smaller than they reach, and the fingers put on it.
    pub struct PlantedCylinder {
        /// A point of the axis (the fingertips' centroid).
        pub centre: Vector3<f64>,
        /// The axis.
        pub axis: Vector3<f64>,
        /// Frame B: x towards the thumb's contact, z along the axis.
        pub orientation: nalgebra::Matrix3<f64>,
        /// Radius.
        pub radius: f64,
        /// Outward normals at the three contacts.
        pub normals: [Vector3<f64>; 3],
        /// Contact heights along the axis.
        pub heights: [f64; 3],
        /// Joint angles touching it.
        pub q: [[f64; 4]; 3],
        /// Fingertip contact coordinates (alpha, beta).
        pub fingertip: [(f64, f64); 3],
    }

    impl PlantedCylinder {
        /// The grasp as a tracking state and the three contacts' surface.
        pub fn tracking_start(
            &self,
        ) -> (
            handctl_core::grasp::tracking::TrackState<f64>,
            [handctl_core::grasp::tracking::Surface<f64>; 3],
        ) {
            use handctl_core::grasp::tracking::{Contact, Surface, TrackState};
            let contacts: [Contact<f64>; 3] = core::array::from_fn(|i| {
                let local = self.orientation.transpose() * self.normals[i];
                Contact {
                    alpha: self.fingertip[i].0,
                    beta: self.fingertip[i].1,
                    eta: local.y.atan2(local.x),
                    zeta: self.heights[i],
                }
            });
            let state = TrackState {
                position: self.centre,
                orientation: self.orientation,
                contacts,
                q: self.q,
            };
            (
                state,
                [Surface::Cylinder {
                    radius: self.radius,
                }; 3],
            )
        }
    }

    /// See [`PlantedCylinder`].
    pub fn planted_cylinder() -> PlantedCylinder {
        let f = fingers();
        let r_tip = f[0].fingertip_radius;
        let p: [Vector3<f64>; 3] = core::array::from_fn(|i| f[i].fingertip_origin(NOMINAL[i]));
        let centre = (p[0] + p[1] + p[2]) / 3.0;
        let axis = (p[1] - p[0]).cross(&(p[2] - p[0])).normalize();
        let radial = p.map(|pi| {
            let d = pi - centre;
            d - axis * d.dot(&axis)
        });
        let radius = radial
            .iter()
            .map(|d| d.norm())
            .fold(f64::INFINITY, f64::min)
            - r_tip
            - 3.0;
        let x = radial[0].normalize();
        let orientation = nalgebra::Matrix3::from_columns(&[x, axis.cross(&x), axis]);
        let normals = radial.map(|d| d.normalize());
        let heights = p.map(|pi| (pi - centre).dot(&axis));
        let points: [Vector3<f64>; 3] =
            core::array::from_fn(|i| centre + axis * heights[i] + normals[i] * radius);
        let (q, fingertip) = place_all(points, normals);
        PlantedCylinder {
            centre,
            axis,
            orientation,
            radius,
            normals,
            heights,
            q,
            fingertip,
        }
    }
}

/// A controller on its own, stepped every 20 ms of simulated time, with
/// the host's and the exoskeleton's encoders.
pub struct Rig {
    /// The controller under test.
    pub controller: handctl_core::controller::Controller,
    /// The host's messages.
    pub host: handctl_core::wire::Encoder,
    /// The exoskeleton's potentiometer frames.
    pub exoskeleton: handctl_host_sim::exoskeleton::Exoskeleton,
    /// The next step's instant.
    pub now_ms: u64,
}

impl Rig {
    /// A fresh controller with `config`.
    pub fn new(config: handctl_core::controller::ControllerConfig) -> Self {
        Rig {
            host: handctl_core::wire::Encoder::new(config.node),
            controller: handctl_core::controller::Controller::new(config),
            exoskeleton: handctl_host_sim::exoskeleton::Exoskeleton::for_node(config.node),
            now_ms: 0,
        }
    }

    /// One step with `frames`; what the controller sent, decoded. No frame
    /// may be dropped.
    pub fn step(&mut self, frames: &[CanFrame]) -> Vec<handctl_core::wire::Message> {
        use handctl_core::controller::{Outbox, RECOMMENDED_OUTBOX};
        let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
        self.controller.step(
            handctl_core::Instant::from_millis(self.now_ms),
            frames,
            &mut outbox,
        );
        self.now_ms += 20;
        assert_eq!(self.controller.statistics().frames_dropped, 0);
        outbox
            .as_slice()
            .iter()
            .map(|f| {
                handctl_core::wire::Message::parse(f, self.host.node())
                    .unwrap()
                    .0
            })
            .collect()
    }

    /// One step with a message from the host.
    pub fn send(
        &mut self,
        message: handctl_core::wire::Message,
    ) -> Vec<handctl_core::wire::Message> {
        let frame = self.host.encode(&message);
        self.step(&[frame])
    }

    /// One step with a complete sample of the 16 channels.
    pub fn sample(&mut self, counts: [u16; 16]) -> Vec<handctl_core::wire::Message> {
        self.sample_partial(counts, [true; 4])
    }

    /// One step with the sample's frames of the groups marked `delivered`
    /// (every group is encoded, so a lost frame's counter step is lost
    /// too, as on a bus).
    pub fn sample_partial(
        &mut self,
        counts: [u16; 16],
        delivered: [bool; 4],
    ) -> Vec<handctl_core::wire::Message> {
        let frames: Vec<CanFrame> = self
            .exoskeleton
            .frames(&counts)
            .into_iter()
            .zip(delivered)
            .filter_map(|(frame, delivered)| delivered.then_some(frame))
            .collect();
        self.step(&frames)
    }
}
