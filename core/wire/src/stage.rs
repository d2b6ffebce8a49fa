//! The stages the controller meters, by their wire code (the cost report,
//! `docs/performance.md`).

/// What the controller meters. The codes are the wire's (`StageCost`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Decoding one received frame: CRC with data ID, alive counter, fields.
    Decode = 0,
    /// One complete sample: 16 channels calibrated in fixed point, and the
    /// plausibility checks.
    Calibration = 1,
    /// The forward kinematics of one LMS finger (probe).
    Kinematics = 2,
    /// The joint angles and fingertip of one finger, exact wrap model
    /// (seed 000, eq. 9): in profile mode, per finger and joint delay.
    JointModel = 3,
    /// The same from the polynomial surrogate (probe).
    Surrogate = 4,
    /// One step of the grasp tracker (Levenberg-Marquardt, seed 003).
    Tracking = 5,
    /// One recognition of the tracked grasp (seed 004).
    Recognition = 6,
    /// One sample of a streamed grasp plan (inverse kinematics, seed 001).
    PlanSample = 7,
    /// A whole grasp plan: posture search and trajectory, every slice.
    Planning = 8,
    /// The largest piece of planning done within one call of the
    /// controller.
    PlanningSlice = 9,
    /// Encoding one outgoing frame.
    Encode = 10,
    /// The initial grasp (seed 003, section 3.2) after a grasp command.
    InitialGrasp = 11,
    /// Everything the controller did in one 50 Hz period in idle mode.
    StepIdle = 12,
    /// ... in exoskeleton mode (every frame of a sample, the commands, the
    /// tracking, the heartbeat).
    StepExoskeleton = 13,
    /// ... in profile mode.
    StepProfile = 14,
    /// One Levenberg-Marquardt iteration of the tracker: calls are
    /// iterations, the worst is the worst step's ticks per iteration.
    TrackingIteration = 15,
    /// The planning done in one profile period's idle time (the period's
    /// share of fingers, [`Stage::PlanningSlice`] by slice): what a plan
    /// takes of a period outside its step.
    PlanningPeriod = 16,
}

/// Number of [`Stage`]s.
pub const STAGES: usize = 17;

impl Stage {
    /// Every stage, in code order.
    pub const ALL: [Stage; STAGES] = [
        Stage::Decode,
        Stage::Calibration,
        Stage::Kinematics,
        Stage::JointModel,
        Stage::Surrogate,
        Stage::Tracking,
        Stage::Recognition,
        Stage::PlanSample,
        Stage::Planning,
        Stage::PlanningSlice,
        Stage::Encode,
        Stage::InitialGrasp,
        Stage::StepIdle,
        Stage::StepExoskeleton,
        Stage::StepProfile,
        Stage::TrackingIteration,
        Stage::PlanningPeriod,
    ];

    /// The wire code.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The stage of wire code `code`.
    pub fn from_code(code: u8) -> Option<Stage> {
        Stage::ALL.get(usize::from(code)).copied()
    }

    /// A short name for reports.
    pub const fn name(self) -> &'static str {
        match self {
            Stage::Decode => "decode",
            Stage::Calibration => "calibration",
            Stage::Kinematics => "kinematics",
            Stage::JointModel => "joint-model",
            Stage::Surrogate => "surrogate",
            Stage::Tracking => "tracking",
            Stage::Recognition => "recognition",
            Stage::PlanSample => "plan-sample",
            Stage::Planning => "planning",
            Stage::PlanningSlice => "planning-slice",
            Stage::Encode => "encode",
            Stage::InitialGrasp => "initial-grasp",
            Stage::StepIdle => "step-idle",
            Stage::StepExoskeleton => "step-exoskeleton",
            Stage::StepProfile => "step-profile",
            Stage::TrackingIteration => "tracking-iteration",
            Stage::PlanningPeriod => "planning-period",
        }
    }
}
