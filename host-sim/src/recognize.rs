//! `handctl recognize CONTACTS.toml`: a contact web from a file
//! (`examples/grasps/*.toml`), its best and runner-up virtual-finger
//! configurations, and the power-grasp class with its discrimination
//! functions.

use crate::config::{self, ConfigError};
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
}

const FINGERS: [&str; 6] = ["palm", "thumb", "index", "middle", "ring", "little"];

/// Loads a contacts file and recognises the grasp.
pub fn recognize(path: &Path) -> Result<RecognitionReport, ConfigError> {
    let file: File = config::load_toml(path)?;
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
        .map_err(|e| ConfigError::invalid(path, "contacts", format!("{e:?}")))?;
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
    Ok(RecognitionReport {
        name: file.name,
        best: report(best),
        runner_up: second.map(report),
        volar,
        class,
        planar: classification.planar,
        tau,
    })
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
