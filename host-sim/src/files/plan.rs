//! Grasp-plan files (`plans/*.toml`): the object, the closing duration,
//! the search (`method = "global"`, the default, or `"fminsearch"` from a
//! `start`, the seed's) and its tolerances, optionally the hand. The plan's
//! report, CSV trajectory and drawings are [`crate::report::plan`].

use crate::files::{self, ConfigError};
use handctl_core::planner::{Cylinder, GraspPlan, PlanError, PlannerHand, SearchMethod};
use handctl_core::solver::NelderMeadOptions;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandSpec {
    palm_mm: f64,
    #[serde(deserialize_with = "crate::files::exact")]
    links_mm: [f64; 3],
    #[serde(deserialize_with = "crate::files::exact")]
    thickness_mm: [f64; 4],
    #[serde(deserialize_with = "crate::files::exact_rows")]
    mcp_offsets_mm: [[f64; 2]; 4],
    mcp_limit_deg: f64,
    mcp_extension_deg: f64,
    pip_limit_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    radius_mm: f64,
    x_mm: f64,
    z_mm: f64,
    inclination_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SearchSpec {
    /// `"global"` (the default) or `"fminsearch"`.
    method: Option<String>,
    /// `fminsearch`'s start.
    #[serde(default, deserialize_with = "crate::files::exact_option")]
    start: Option<[f64; 2]>,
    /// The global search's scan points.
    scan_points: Option<u16>,
    /// The global search's local searches.
    starts: Option<u8>,
    x_tolerance: f64,
    f_tolerance: f64,
    max_evaluations: u32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    rate_hz: f64,
    duration_s: f64,
    hand: Option<HandSpec>,
    object: ObjectSpec,
    search: SearchSpec,
}

/// A validated plan file.
#[derive(Clone, Debug)]
pub struct PlanFile {
    /// A name for reports.
    pub name: String,
    /// Where it came from.
    pub source: PathBuf,
    /// Sample rate of the trajectory (the controller's).
    pub rate_hz: f64,
    /// Seconds of closing.
    pub duration_s: f64,
    /// The hand (Table I unless the file says otherwise).
    pub hand: PlannerHand<f64>,
    /// The object.
    pub object: Cylinder<f64>,
    /// How the posture is searched.
    pub method: SearchMethod<f64>,
    /// Search settings.
    pub options: NelderMeadOptions,
}

impl PlanFile {
    /// Loads and validates a plan file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: File = files::load_toml(path)?;
        files::check_range(path, "rate_hz", file.rate_hz, 1.0, 1000.0, "Hz")?;
        files::check_range(path, "duration_s", file.duration_s, 0.02, 60.0, "s")?;
        let o = &file.object;
        files::check_range(path, "object.radius_mm", o.radius_mm, 1.0, 200.0, "mm")?;
        files::check_range(path, "object.x_mm", o.x_mm, -500.0, 500.0, "mm")?;
        files::check_range(path, "object.z_mm", o.z_mm, -500.0, 500.0, "mm")?;
        if o.z_mm <= o.radius_mm {
            return Err(ConfigError::invalid(
                path,
                "object.z_mm",
                format!(
                    "{} mm puts the object against or behind the palm: its axis must be more \
                     than its radius ({} mm) in front of it",
                    o.z_mm, o.radius_mm
                ),
            ));
        }
        files::check_range(
            path,
            "object.inclination_deg",
            o.inclination_deg,
            -80.0,
            80.0,
            "degrees",
        )?;
        let hand = match &file.hand {
            None => PlannerHand::table_i(),
            Some(h) => {
                files::check_range(path, "hand.palm_mm", h.palm_mm, 1.0, 300.0, "mm")?;
                for (k, v) in h.links_mm.iter().enumerate() {
                    files::check_range(path, &format!("hand.links_mm[{k}]"), *v, 1.0, 200.0, "mm")?;
                }
                for (k, v) in h.thickness_mm.iter().enumerate() {
                    files::check_range(
                        path,
                        &format!("hand.thickness_mm[{k}]"),
                        *v,
                        0.0,
                        100.0,
                        "mm",
                    )?;
                }
                files::check_range(
                    path,
                    "hand.mcp_limit_deg",
                    h.mcp_limit_deg,
                    1.0,
                    120.0,
                    "degrees",
                )?;
                files::check_range(
                    path,
                    "hand.mcp_extension_deg",
                    h.mcp_extension_deg,
                    0.0,
                    60.0,
                    "degrees",
                )?;
                files::check_range(
                    path,
                    "hand.pip_limit_deg",
                    h.pip_limit_deg,
                    1.0,
                    130.0,
                    "degrees",
                )?;
                PlannerHand {
                    palm: h.palm_mm,
                    links: h.links_mm,
                    thickness: h.thickness_mm,
                    mcp_offsets: h.mcp_offsets_mm,
                    mcp_limit: h.mcp_limit_deg.to_radians(),
                    mcp_extension: h.mcp_extension_deg.to_radians(),
                    pip_limit: h.pip_limit_deg.to_radians(),
                }
            }
        };
        let s = &file.search;
        let method = match s.method.as_deref().unwrap_or("global") {
            "fminsearch" => {
                let Some(start) = s.start else {
                    return Err(ConfigError::invalid(
                        path,
                        "search.start",
                        "method = \"fminsearch\" needs a start [x mm, alpha degrees]",
                    ));
                };
                files::check_range(path, "search.start[0]", start[0], -500.0, 500.0, "mm (x)")?;
                files::check_range(
                    path,
                    "search.start[1]",
                    start[1],
                    -90.0,
                    90.0,
                    "degrees (alpha)",
                )?;
                if s.scan_points.is_some() || s.starts.is_some() {
                    return Err(ConfigError::invalid(
                        path,
                        "search.scan_points",
                        "scan_points and starts belong to method = \"global\"",
                    ));
                }
                SearchMethod::Fminsearch { start }
            }
            "global" => {
                if s.start.is_some() {
                    return Err(ConfigError::invalid(
                        path,
                        "search.start",
                        "the global search (the default method) takes no start: add \
                         method = \"fminsearch\" to search from it, or remove it",
                    ));
                }
                use handctl_core::planner::search::{SCAN_POINTS, STARTS};
                let scan_points = s.scan_points.unwrap_or(SCAN_POINTS);
                let starts = s.starts.unwrap_or(STARTS);
                if !(3..=1000).contains(&scan_points) {
                    return Err(ConfigError::invalid(
                        path,
                        "search.scan_points",
                        "must be 3 to 1000",
                    ));
                }
                if !(1..=handctl_core::planner::search::MAX_STARTS as u8).contains(&starts) {
                    return Err(ConfigError::invalid(
                        path,
                        "search.starts",
                        format!("must be 1 to {}", handctl_core::planner::search::MAX_STARTS),
                    ));
                }
                SearchMethod::Global {
                    scan_points,
                    starts,
                }
            }
            other => {
                return Err(ConfigError::invalid(
                    path,
                    "search.method",
                    format!("{other:?}: must be \"global\" or \"fminsearch\""),
                ));
            }
        };
        files::check_range(path, "search.x_tolerance", s.x_tolerance, 1e-12, 100.0, "")?;
        files::check_range(path, "search.f_tolerance", s.f_tolerance, 1e-12, 1e6, "")?;
        if s.max_evaluations == 0 {
            return Err(ConfigError::invalid(
                path,
                "search.max_evaluations",
                "must be at least 1",
            ));
        }
        Ok(PlanFile {
            name: file.name,
            source: path.to_path_buf(),
            rate_hz: file.rate_hz,
            duration_s: file.duration_s,
            hand,
            object: Cylinder {
                radius: o.radius_mm,
                x: o.x_mm,
                z: o.z_mm,
                inclination: o.inclination_deg.to_radians(),
            },
            method,
            options: NelderMeadOptions {
                x_tolerance: s.x_tolerance,
                f_tolerance: s.f_tolerance,
                max_evaluations: s.max_evaluations,
                max_iterations: s.max_evaluations,
            },
        })
    }

    /// Plans it.
    pub fn plan(&self) -> Result<GraspPlan<f64>, PlanError> {
        GraspPlan::sampled(
            &self.hand,
            &self.object,
            &self.method,
            &self.options,
            self.duration_s,
            1.0 / self.rate_hz,
        )
    }

    /// Eq. (1) at `x` mm and `alpha` degrees (infinite where no posture
    /// exists).
    pub fn objective(&self, x: f64, alpha_deg: f64) -> f64 {
        handctl_core::planner::objective(&self.hand, &self.object, x, alpha_deg.to_radians())
    }

    /// Samples of the trajectory, one per controller period, end included.
    pub fn samples(&self) -> usize {
        (self.duration_s * self.rate_hz).round() as usize + 1
    }
}
