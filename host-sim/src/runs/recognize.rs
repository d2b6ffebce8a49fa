//! `handctl recognize CONTACTS.toml`: a contact web from a file
//! (`examples/grasps/*.toml`), its best and runner-up virtual-finger
//! configurations, and the power-grasp class with its discrimination
//! functions.

use crate::files::{self, ConfigError};
use handctl_core::recognition::{Contact, ContactWeb, PowerGrasp, best_configurations, classify};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactSpec {
    finger: String,
    point: [f64; 3],
    normal: [f64; 3],
    #[serde(default)]
    force: Option<[f64; 3]>,
    /// "tip" (default), "middle", "proximal" or "side".
    #[serde(default)]
    segment: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    #[serde(default)]
    thumb_abduction_deg: f64,
    contacts: Vec<ContactSpec>,
}

/// A configuration in the report.
#[derive(Clone, Debug, Serialize)]
pub struct ConfigurationReport {
    /// The seed's notation, e.g. `{(1)(23)}`.
    pub config: String,
    /// `C_eff`.
    pub c_eff: f64,
}

/// What `handctl recognize --json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct RecognitionReport {
    /// The file's name field.
    pub name: String,
    /// The best configuration.
    pub best: ConfigurationReport,
    /// The runner-up, when there is one.
    pub runner_up: Option<ConfigurationReport>,
    /// The palm touches the object.
    pub volar: bool,
    /// The class (`docs/recognition.md`).
    pub class: String,
    /// The web is roughly planar.
    pub planar: bool,
    /// The discrimination functions (volar grasps).
    pub tau: BTreeMap<&'static str, f64>,
    /// The oppositions between the best configuration's virtual fingers
    /// (section 2.4): `palm` when one side holds the palm, `side` for the
    /// thumb against the side of a finger, `pad` otherwise, e.g.
    /// `pad: (1) vs (23)`.
    pub oppositions: Vec<String>,
}

const FINGERS: [&str; 6] = ["palm", "thumb", "index", "middle", "ring", "little"];

/// Every pair of virtual fingers of `best`, named by the kind of
/// opposition between them.
fn oppositions(
    web: &ContactWeb<f64>,
    best: &handctl_core::recognition::Scored<f64>,
) -> Vec<String> {
    let configuration = &best.configuration;
    let n = usize::from(configuration.fingers);
    let members = |v: u8| -> Vec<u8> {
        (0..n)
            .filter(|&k| configuration.block[k] == v)
            .map(|k| configuration.ids[k])
            .collect()
    };
    let side_of = |ids: &[u8]| {
        web.contacts()
            .any(|c| ids.contains(&c.finger) && c.finger >= 2 && c.segment == 3)
    };
    let name = |ids: &[u8]| format!("({})", ids.iter().map(u8::to_string).collect::<String>());
    let vfs = configuration.virtual_fingers();
    let mut out = Vec::new();
    for a in 0..vfs {
        for b in (a + 1)..vfs {
            let (ma, mb) = (members(a), members(b));
            let kind = if ma.contains(&0) || mb.contains(&0) {
                "palm"
            } else if (ma.contains(&1) && side_of(&mb)) || (mb.contains(&1) && side_of(&ma)) {
                "side"
            } else {
                "pad"
            };
            out.push(format!("{kind}: {} vs {}", name(&ma), name(&mb)));
        }
    }
    out
}

/// Loads a contacts file and recognises the grasp.
pub fn recognize(path: &Path) -> Result<RecognitionReport, ConfigError> {
    recognize_with_web(path).map(|(report, _)| report)
}

/// The contact web drawn on its contact polygon's plane: each contact a dot
/// coloured by its virtual finger in the best configuration, its force an
/// arrow, the web's edges between consecutive fingers, the notation and
/// the class as the title.
pub fn svg(path: &Path) -> Result<String, ConfigError> {
    use std::fmt::Write as _;
    let (report, (web, best)) = recognize_with_web(path)?;
    let normal = web.plane_normal.unwrap_or_else(Vector3::z);
    let seed = if normal.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = (seed - normal * seed.dot(&normal)).normalize();
    let v = normal.cross(&u);
    let contacts: Vec<_> = web.contacts().copied().collect();
    let project = |p: &Vector3<f64>| (p.dot(&u), -p.dot(&v));
    let (mut lo_x, mut hi_x, mut lo_y, mut hi_y) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for c in &contacts {
        let (x, y) = project(&c.point);
        lo_x = lo_x.min(x);
        hi_x = hi_x.max(x);
        lo_y = lo_y.min(y);
        hi_y = hi_y.max(y);
    }
    let size = (hi_x - lo_x).max(hi_y - lo_y).max(1.0);
    let margin = 0.35 * size;
    let colours = ["#1f77b4", "#d62728", "#2ca02c"];
    let mut body = String::new();
    let position_of = |finger: u8| web.fingers().iter().position(|f| f.id == finger);
    for (k, c) in contacts.iter().enumerate() {
        let (x, y) = project(&c.point);
        let vf = position_of(c.finger)
            .and_then(|i| best.configuration.block.get(i).copied())
            .unwrap_or(0);
        let colour = colours[usize::from(vf) % 3];
        let force = c.force.unwrap_or(-c.normal.normalize());
        let (fx, fy) = (force.dot(&u), -force.dot(&v));
        let scale = 0.25 * size / force.norm().max(1e-9);
        if let Some(next) = contacts.get(k + 1) {
            let (nx, ny) = project(&next.point);
            let _ = writeln!(
                body,
                r##"<line x1="{x:.2}" y1="{y:.2}" x2="{nx:.2}" y2="{ny:.2}" stroke="#bbb" stroke-width="{:.2}"/>"##,
                size * 0.005
            );
        }
        let _ = writeln!(
            body,
            r#"<line x1="{x:.2}" y1="{y:.2}" x2="{:.2}" y2="{:.2}" stroke="{colour}" stroke-width="{:.2}"/><circle cx="{x:.2}" cy="{y:.2}" r="{:.2}" fill="{colour}"/><text x="{:.2}" y="{:.2}" font-size="{:.2}">{}</text>"#,
            x + fx * scale,
            y + fy * scale,
            size * 0.01,
            size * 0.025,
            x + size * 0.03,
            y - size * 0.03,
            size * 0.05,
            c.finger
        );
    }
    Ok(format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" viewBox="{:.2} {:.2} {:.2} {:.2}" width="480" height="480" font-family="sans-serif">
<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="white"/>
<text x="{:.2}" y="{:.2}" font-size="{:.2}">{} C_eff {:.3}: {}</text>
{body}</svg>
"##,
        lo_x - margin,
        lo_y - margin,
        size + 2.0 * margin,
        size + 2.0 * margin,
        lo_x - margin,
        lo_y - margin,
        size + 2.0 * margin,
        size + 2.0 * margin,
        lo_x - margin * 0.9,
        lo_y - margin * 0.7,
        size * 0.04,
        report.best.config,
        report.best.c_eff,
        report.class
    ))
}

type WebAndBest = (ContactWeb<f64>, handctl_core::recognition::Scored<f64>);

fn recognize_with_web(path: &Path) -> Result<(RecognitionReport, WebAndBest), ConfigError> {
    let file: File = files::load_toml(path)?;
    let mut contacts = Vec::new();
    for (k, c) in file.contacts.iter().enumerate() {
        let finger = FINGERS
            .iter()
            .position(|f| *f == c.finger)
            .or_else(|| c.finger.parse::<usize>().ok().filter(|&i| i < 6))
            .ok_or_else(|| {
                ConfigError::invalid(
                    path,
                    format!("contacts[{k}].finger"),
                    format!(
                        "{:?}: palm, thumb, index, middle, ring, little or 0-5",
                        c.finger
                    ),
                )
            })?;
        let segment = match c.segment.as_deref().unwrap_or("tip") {
            "tip" => 0,
            "middle" => 1,
            "proximal" => 2,
            "side" => 3,
            other => {
                return Err(ConfigError::invalid(
                    path,
                    format!("contacts[{k}].segment"),
                    format!("{other:?}: tip, middle, proximal or side"),
                ));
            }
        };
        contacts.push(Contact {
            finger: finger as u8,
            point: Vector3::from(c.point),
            normal: Vector3::from(c.normal),
            force: c.force.map(Vector3::from),
            segment,
        });
    }
    let web = ContactWeb::new(&contacts)
        .map_err(|e| ConfigError::invalid(path, "contacts", e.to_string()))?;
    let (best, second) = best_configurations(web.fingers())
        .ok_or_else(|| ConfigError::invalid(path, "contacts", "no contact"))?;
    let report = |s: handctl_core::recognition::Scored<f64>| ConfigurationReport {
        config: s.configuration.to_string(),
        c_eff: s.c_eff,
    };
    let volar = web.volar();
    let classification = classify(&web, best.c_eff, file.thumb_abduction_deg);
    let mut tau = BTreeMap::new();
    if volar {
        for (category, value) in PowerGrasp::DISCRIMINATED.iter().zip(classification.tau) {
            tau.insert(category.name(), value);
        }
    }
    let class = classification.class.name().to_string();
    let oppositions = oppositions(&web, &best);
    Ok((
        RecognitionReport {
            name: file.name,
            best: report(best),
            runner_up: second.map(report),
            volar,
            class,
            planar: classification.planar,
            tau,
            oppositions,
        },
        (web, best),
    ))
}

impl RecognitionReport {
    /// A few lines for a terminal.
    pub fn summary(&self) -> String {
        let mut out = format!(
            "grasp {}\nbest           {} C_eff = {:.3}\n",
            self.name, self.best.config, self.best.c_eff
        );
        if let Some(r) = &self.runner_up {
            out += &format!("runner-up      {} C_eff = {:.3}\n", r.config, r.c_eff);
        }
        if !self.oppositions.is_empty() {
            out += &format!("oppositions    {}\n", self.oppositions.join(", "));
        }
        out += &format!("class          {}", self.class);
        if !self.tau.is_empty() {
            let taus: Vec<String> = self
                .tau
                .iter()
                .map(|(k, v)| format!("{k} {v:.3}"))
                .collect();
            out += &format!(" (tau: {})", taus.join(", "));
        }
        out.push('\n');
        out
    }
}
