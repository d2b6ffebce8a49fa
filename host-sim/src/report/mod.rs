//! What the runs produce besides their own reports: SVG drawings
//! ([`svg`], [`grasp_plots`]) and the Markdown of `docs/validation.md`
//! ([`validation`], [`grasp_validation`], [`recognition_synth`]); and the
//! [`RunReport`] trait every run's report implements, through which the
//! command line prints it.

pub mod bench;
pub mod grasp_plots;
pub mod grasp_validation;
pub mod plan;
pub mod recognition_synth;
pub mod svg;
pub mod validation;

/// A run's outcome: printed as a summary or as JSON, and passed or not.
/// The command line prints every run's report through it.
pub trait RunReport: serde::Serialize {
    /// A human-readable summary, one item per line.
    fn summary(&self) -> String;

    /// True when every check of the run held (a report without checks
    /// always passes).
    fn passed(&self) -> bool;
}

/// Implements [`RunReport`] for a report with an inherent `summary()` and,
/// unless `always passes` is said, a `passed` field.
macro_rules! run_report {
    ($report:ty) => {
        impl $crate::report::RunReport for $report {
            fn summary(&self) -> String {
                <$report>::summary(self)
            }
            fn passed(&self) -> bool {
                self.passed
            }
        }
    };
    ($report:ty, always passes) => {
        impl $crate::report::RunReport for $report {
            fn summary(&self) -> String {
                <$report>::summary(self)
            }
            fn passed(&self) -> bool {
                true
            }
        }
    };
}

run_report!(crate::runs::sim::Report);
run_report!(crate::runs::faults::FaultReport);
run_report!(crate::runs::grasp::run::GraspReport);
run_report!(crate::runs::profile::ProfileReport);
run_report!(crate::runs::plan::PlanRunReport);
run_report!(crate::runs::bench::BenchReport);
run_report!(crate::runs::recognize::RecognitionReport, always passes);
run_report!(crate::runs::replay::ReplayReport, always passes);
run_report!(plan::PlanReport, always passes);
