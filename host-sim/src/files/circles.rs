//! Circle-configuration files (`examples/circles/*.toml`) and the roots of
//! their residuals, for `handctl circles`. The format is documented in
//! `docs/circles.md`.

use crate::files::wrap_hand::{WrapHand, WrapHandFinger};
use crate::files::{self, ConfigError};
use handctl_core::circles::configuration::{bounded_numerators, numerators};
use handctl_core::circles::{
    Bounded, BoundedCircle, Circle, CircleError, CircleName, Configuration, Interaction,
    Interactions, RootKind, RootOptions, Roots, configuration_matrix,
};
use handctl_core::joint_model::Polynomial;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FingertipSpec {
    radius_mm: Option<f64>,
    x_poly: Option<Vec<f64>>,
    y_poly: Option<Vec<f64>>,
    hand: Option<String>,
    finger: Option<String>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum RelativeTo {
    Origin,
    VirtualCentre,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    radius_mm: f64,
    x_mm: f64,
    y_mm: f64,
    relative_to: RelativeTo,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum InteractionKind {
    ExternalTangent,
    InternalTangent,
    Angle,
    Geometric,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InteractionSpec {
    circles: [String; 2],
    kind: InteractionKind,
    angle_deg: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CirclesFile {
    configuration: String,
    #[serde(deserialize_with = "crate::files::exact")]
    r_range_mm: [f64; 2],
    virtual_circle_offset_mm: f64,
    #[serde(default)]
    fingertips: BTreeMap<String, FingertipSpec>,
    #[serde(default)]
    objects: BTreeMap<String, ObjectSpec>,
    #[serde(default)]
    interactions: Vec<InteractionSpec>,
}

/// Where a fingertip circle's centre comes from.
#[derive(Clone, Debug)]
pub enum TipSource {
    /// Polynomials in R (ascending coefficients), as eq. 11.
    Polynomials {
        /// x(R).
        x: Polynomial<f64>,
        /// y(R).
        y: Polynomial<f64>,
    },
    /// The exact wrap model of a hand-file finger.
    Hand(Box<WrapHandFinger>),
}

/// A circle whose geometry depends on R.
#[derive(Clone, Debug)]
pub enum CircleSpec {
    /// A fingertip: fixed radius, centre from its source.
    Fingertip {
        /// Radius.
        radius: f64,
        /// Centre.
        source: TipSource,
    },
    /// The virtual circle: radius R at `(0, R + offset)`.
    Virtual {
        /// `t0` of the index finger.
        offset: f64,
    },
    /// An object circle, fixed or riding with the virtual circle's centre.
    Object {
        /// Radius.
        radius: f64,
        /// Centre x.
        x: f64,
        /// Centre y (from the origin, or above the virtual centre).
        y: f64,
        /// True when `y` is measured from `R + offset`.
        follows_r: bool,
        /// The virtual circle's offset.
        offset: f64,
    },
}

/// `p(r)` by Horner's rule with its rounding bound (the coefficients and `r`
/// taken as exact).
fn horner(p: &Polynomial<f64>, r: f64) -> Bounded {
    p.coefficients()
        .iter()
        .rev()
        .fold(Bounded::exact(0.0), |acc, &c| acc * r + c)
}

/// The error bound assumed for a wrap-model fingertip: 64 rounding units of
/// the finger's length and the tip's coordinates. The model's arccos and
/// sine/cosine are each within a few units; 64 leaves room for the chain of
/// three joints, but it is an estimate, not a derived bound.
fn wrap_tip_error(finger: &WrapHandFinger, x: f64, y: f64) -> f64 {
    let length: f64 = finger.model.phalanges().length.iter().sum();
    64.0 * f64::EPSILON * (length + x.abs() + y.abs())
}

impl CircleSpec {
    /// The circle at radius `r`.
    pub fn at(&self, r: f64) -> Circle<f64> {
        match self {
            CircleSpec::Fingertip { radius, source } => {
                let (x, y) = match source {
                    TipSource::Polynomials { x, y } => (x.eval(r), y.eval(r)),
                    TipSource::Hand(finger) => {
                        finger.tip(r).map_or((f64::NAN, f64::NAN), |p| (p.x, p.y))
                    }
                };
                Circle::new(x, y, *radius)
            }
            CircleSpec::Virtual { offset } => Circle::new(0.0, r + offset, r),
            CircleSpec::Object {
                radius,
                x,
                y,
                follows_r,
                offset,
            } => Circle::new(*x, if *follows_r { r + offset + y } else { *y }, *radius),
        }
    }

    /// The circle at radius `r`, with bounds on the rounding error of its
    /// centre and radius.
    pub fn at_bounded(&self, r: f64) -> BoundedCircle {
        let radius = Bounded::exact;
        match self {
            CircleSpec::Fingertip { radius: t, source } => {
                let (x, y) = match source {
                    TipSource::Polynomials { x, y } => (horner(x, r), horner(y, r)),
                    TipSource::Hand(finger) => match finger.tip(r) {
                        Ok(p) => {
                            let e = wrap_tip_error(finger, p.x, p.y);
                            (Bounded::new(p.x, e), Bounded::new(p.y, e))
                        }
                        Err(_) => (Bounded::exact(f64::NAN), Bounded::exact(f64::NAN)),
                    },
                };
                BoundedCircle {
                    x,
                    y,
                    radius: radius(*t),
                }
            }
            CircleSpec::Virtual { offset } => BoundedCircle {
                x: Bounded::exact(0.0),
                y: Bounded::exact(r) + *offset,
                radius: radius(r),
            },
            CircleSpec::Object {
                radius: rho,
                x,
                y,
                follows_r,
                offset,
            } => BoundedCircle {
                x: Bounded::exact(*x),
                y: if *follows_r {
                    Bounded::exact(r) + *offset + *y
                } else {
                    Bounded::exact(*y)
                },
                radius: radius(*rho),
            },
        }
    }
}

/// A validated circle-configuration problem.
#[derive(Clone, Debug)]
pub struct CircleProblem {
    /// Which of the six.
    pub configuration: Configuration,
    /// The four circles in matrix order.
    pub circles: [CircleSpec; 4],
    /// Their names.
    pub names: [CircleName; 4],
    /// The interactions (eq. 7, plus overrides).
    pub interactions: Interactions<f64>,
    /// Search interval.
    pub r_range: [f64; 2],
}

/// The roots of eq. 3-5, as `handctl circles --json` prints them.
#[derive(Clone, Debug, Serialize)]
pub struct CircleReport {
    /// Configuration name.
    pub configuration: String,
    /// Roots of eq. 3, mm, ascending.
    pub eq3: Vec<f64>,
    /// Roots of eq. 4.
    pub eq4: Vec<f64>,
    /// Roots of eq. 5.
    pub eq5: Vec<f64>,
    /// Radii where the configuration matrix is singular (poles), mm.
    pub poles: Vec<f64>,
    /// Of the roots, those where the residual touches zero without crossing.
    pub tangential: Vec<f64>,
    /// Every root of eq. 3, 4 and 5 with its kind and error bound.
    pub roots: Vec<RootEntry>,
    /// The search interval.
    pub r_range_mm: [f64; 2],
}

/// One root in [`CircleReport::roots`].
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RootEntry {
    /// 3, 4 or 5.
    pub equation: u8,
    /// Where, mm.
    pub r_mm: f64,
    /// `"simple"` (the residual crosses zero) or `"tangential"` (it touches
    /// zero within its rounding error).
    pub kind: &'static str,
    /// Half-width of the interval around `r_mm` that encloses the root, mm.
    pub error_mm: f64,
}

fn label(name: &str) -> Option<CircleName> {
    CircleName::ALL.into_iter().find(|c| c.label() == name)
}

impl CircleProblem {
    /// Loads a problem file. Hand paths are relative to the file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: CirclesFile = files::load_toml(path)?;
        let configuration = Configuration::from_name(&file.configuration).ok_or_else(|| {
            let known: Vec<_> = Configuration::ALL.iter().map(|c| c.name()).collect();
            ConfigError::invalid(
                path,
                "configuration",
                format!(
                    "unknown {:?}; known: {}",
                    file.configuration,
                    known.join(", ")
                ),
            )
        })?;
        let [lo, hi] = file.r_range_mm;
        files::check_range(path, "r_range_mm[0]", lo, 1e-6, 1e5, "mm")?;
        files::check_range(path, "r_range_mm[1]", hi, lo + 1e-6, 1e5, "mm")?;
        let offset = file.virtual_circle_offset_mm;
        files::check_range(path, "virtual_circle_offset_mm", offset, -1e4, 1e4, "mm")?;
        let mut specs = Vec::new();
        for name in configuration.circles() {
            let spec = match name {
                CircleName::R => CircleSpec::Virtual { offset },
                CircleName::T | CircleName::I => {
                    let key = name.label();
                    let tip = file.fingertips.get(key).ok_or_else(|| {
                        ConfigError::invalid(
                            path,
                            format!("fingertips.{key}"),
                            format!("{} needs this fingertip", configuration.name()),
                        )
                    })?;
                    fingertip(path, key, tip)?
                }
                CircleName::O | CircleName::O1 | CircleName::O2 => {
                    let key = name.label();
                    let object = file.objects.get(key).ok_or_else(|| {
                        ConfigError::invalid(
                            path,
                            format!("objects.{key}"),
                            format!("{} needs this object circle", configuration.name()),
                        )
                    })?;
                    files::check_range(
                        path,
                        &format!("objects.{key}.radius_mm"),
                        object.radius_mm,
                        1e-9,
                        1e5,
                        "mm",
                    )?;
                    files::check_range(
                        path,
                        &format!("objects.{key}.x_mm"),
                        object.x_mm,
                        -1e5,
                        1e5,
                        "mm",
                    )?;
                    files::check_range(
                        path,
                        &format!("objects.{key}.y_mm"),
                        object.y_mm,
                        -1e5,
                        1e5,
                        "mm",
                    )?;
                    CircleSpec::Object {
                        radius: object.radius_mm,
                        x: object.x_mm,
                        y: object.y_mm,
                        follows_r: object.relative_to == RelativeTo::VirtualCentre,
                        offset,
                    }
                }
            };
            specs.push(spec);
        }
        let names = configuration.circles();
        let mut interactions = configuration.interactions();
        for (k, spec) in file.interactions.iter().enumerate() {
            let field = format!("interactions[{k}]");
            let index = |name: &str| {
                let circle = label(name).ok_or_else(|| {
                    ConfigError::invalid(path, &field, format!("unknown circle {name:?}"))
                })?;
                names.iter().position(|n| *n == circle).ok_or_else(|| {
                    ConfigError::invalid(
                        path,
                        &field,
                        format!("{name} is not a circle of {}", configuration.name()),
                    )
                })
            };
            let (i, j) = (index(&spec.circles[0])?, index(&spec.circles[1])?);
            if i == j {
                return Err(ConfigError::invalid(
                    path,
                    &field,
                    "a circle does not interact with itself",
                ));
            }
            let interaction = match spec.kind {
                InteractionKind::ExternalTangent => Interaction::ExternalTangent,
                InteractionKind::InternalTangent => Interaction::InternalTangent,
                InteractionKind::Geometric => Interaction::Geometric,
                InteractionKind::Angle => {
                    let angle = spec.angle_deg.ok_or_else(|| {
                        ConfigError::invalid(
                            path,
                            format!("{field}.angle_deg"),
                            "kind = \"angle\" needs angle_deg",
                        )
                    })?;
                    files::check_range(
                        path,
                        &format!("{field}.angle_deg"),
                        angle,
                        0.0,
                        180.0,
                        "degrees",
                    )?;
                    Interaction::Angle {
                        phi: angle.to_radians(),
                    }
                }
            };
            interactions = interactions.with(i, j, interaction);
        }
        let circles: [CircleSpec; 4] = specs
            .try_into()
            .map_err(|_| ConfigError::invalid(path, "configuration", "four circles expected"))?;
        // A hand-model fingertip exists only inside its valid interval.
        let mut r_range = [lo, hi];
        for spec in &circles {
            if let CircleSpec::Fingertip {
                source: TipSource::Hand(finger),
                ..
            } = spec
            {
                let interval = finger.model.interval();
                r_range[0] = r_range[0].max(interval.min + 1e-9);
                r_range[1] = r_range[1].min(interval.max.unwrap_or(f64::INFINITY));
            }
        }
        if r_range[0] >= r_range[1] || r_range[0].is_nan() {
            return Err(ConfigError::invalid(
                path,
                "r_range_mm",
                "no radius in range is valid for the hand-model fingertips",
            ));
        }
        Ok(CircleProblem {
            configuration,
            circles,
            names,
            interactions,
            r_range,
        })
    }

    /// The four circles at `r`.
    pub fn circles_at(&self, r: f64) -> [Circle<f64>; 4] {
        [
            self.circles[0].at(r),
            self.circles[1].at(r),
            self.circles[2].at(r),
            self.circles[3].at(r),
        ]
    }

    /// Determinant of `f` and the numerators of eq. 3-5 at `r` (NaN where a
    /// circle is undefined).
    pub fn numerators(&self, r: f64) -> (f64, [f64; 3]) {
        let circles = self.circles_at(r);
        let f = configuration_matrix(&circles, &self.interactions);
        match numerators(&circles, &f) {
            Ok(n) => (n.determinant, n.n),
            Err(_) => (f64::NAN, [f64::NAN; 3]),
        }
    }

    /// The residuals of eq. 3-5 at `r`.
    pub fn residuals(&self, r: f64) -> Result<[f64; 3], CircleError> {
        let circles = self.circles_at(r);
        let f = configuration_matrix(&circles, &self.interactions);
        let res = handctl_core::circles::configuration::residuals(&circles, &f)?;
        Ok([res.eq3, res.eq4, res.eq5])
    }

    /// The four circles at `r` with their rounding bounds.
    pub fn bounded_circles_at(&self, r: f64) -> [BoundedCircle; 4] {
        [
            self.circles[0].at_bounded(r),
            self.circles[1].at_bounded(r),
            self.circles[2].at_bounded(r),
            self.circles[3].at_bounded(r),
        ]
    }

    /// Determinant and numerators of eq. 3-5 at `r` with their rounding
    /// bounds (NaN where a circle is undefined).
    pub fn bounded_numerators(&self, r: f64) -> (Bounded, [Bounded; 3]) {
        let nan = Bounded::exact(f64::NAN);
        match bounded_numerators(&self.bounded_circles_at(r), &self.interactions) {
            Ok(n) => (n.determinant, n.n),
            Err(_) => (nan, [nan; 3]),
        }
    }

    /// Every root of eq. 3, 4 and 5 in the range.
    pub fn solve(
        &self,
        options: &RootOptions,
    ) -> Result<CircleReport, handctl_core::circles::RootError> {
        let [lo, hi] = self.r_range;
        let den = |r: f64| self.bounded_numerators(r).0;
        let mut eqs: [Vec<f64>; 3] = Default::default();
        let mut tangential = Vec::new();
        let mut entries = Vec::new();
        let mut poles = Vec::new();
        for ((k, out), equation) in eqs.iter_mut().enumerate().zip(3u8..) {
            let num = |r: f64| self.bounded_numerators(r).1[k];
            let roots = Roots::<64>::of_ratio(&num, &den, lo, hi, options)?;
            for root in roots.roots() {
                out.push(root.r);
                if root.kind == RootKind::Tangential {
                    tangential.push(root.r);
                }
                entries.push(RootEntry {
                    equation,
                    r_mm: root.r,
                    kind: match root.kind {
                        RootKind::Simple => "simple",
                        RootKind::Tangential => "tangential",
                    },
                    error_mm: root.error,
                });
            }
            poles = roots.poles().to_vec();
        }
        tangential.sort_by(f64::total_cmp);
        let [eq3, eq4, eq5] = eqs;
        Ok(CircleReport {
            configuration: self.configuration.name().to_string(),
            eq3,
            eq4,
            eq5,
            poles,
            tangential,
            roots: entries,
            r_range_mm: self.r_range,
        })
    }
}

fn fingertip(path: &Path, key: &str, spec: &FingertipSpec) -> Result<CircleSpec, ConfigError> {
    let field = |name: &str| format!("fingertips.{key}.{name}");
    match (&spec.x_poly, &spec.y_poly, &spec.hand) {
        (Some(x), Some(y), None) => {
            let radius = spec.radius_mm.ok_or_else(|| {
                ConfigError::invalid(
                    path,
                    field("radius_mm"),
                    "polynomial fingertips need radius_mm",
                )
            })?;
            files::check_range(path, &field("radius_mm"), radius, 1e-9, 1e5, "mm")?;
            let poly = |name: &str, c: &[f64]| {
                if c.iter().any(|v| !v.is_finite()) {
                    return Err(ConfigError::invalid(
                        path,
                        field(name),
                        "coefficients must be finite",
                    ));
                }
                Polynomial::new(c).ok_or_else(|| {
                    ConfigError::invalid(path, field(name), "at most 10 coefficients (degree 9)")
                })
            };
            Ok(CircleSpec::Fingertip {
                radius,
                source: TipSource::Polynomials {
                    x: poly("x_poly", x)?,
                    y: poly("y_poly", y)?,
                },
            })
        }
        (None, None, Some(hand)) => {
            let hand_path = path.parent().unwrap_or(Path::new(".")).join(hand);
            let hand = WrapHand::load(&hand_path)?;
            let name = spec.finger.as_deref().ok_or_else(|| {
                ConfigError::invalid(path, field("finger"), "a hand fingertip needs finger")
            })?;
            let finger = hand.finger(name).ok_or_else(|| {
                ConfigError::invalid(
                    path,
                    field("finger"),
                    format!(
                        "no finger {name:?} in {}; it has {:?}",
                        hand_path.display(),
                        hand.finger_names()
                    ),
                )
            })?;
            let radius = spec
                .radius_mm
                .unwrap_or(finger.model.phalanges().thickness[3]);
            files::check_range(path, &field("radius_mm"), radius, 1e-9, 1e5, "mm")?;
            Ok(CircleSpec::Fingertip {
                radius,
                source: TipSource::Hand(Box::new(finger.clone())),
            })
        }
        _ => Err(ConfigError::invalid(
            path,
            format!("fingertips.{key}"),
            "give either x_poly and y_poly (with radius_mm), or hand and finger",
        )),
    }
}
