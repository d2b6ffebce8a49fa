//! `handctl sim GRASP.toml --plot DIR`: the joint angles over time, the
//! object's pose against the truth, and the contact paths on the object
//! (like the paper's Fig. 12-14), as SVG.

use crate::report::svg::{Series, line_chart};
use crate::runs::grasp::run::GraspReport;
use std::path::{Path, PathBuf};

const FINGERS: [&str; 3] = ["thumb", "index", "middle"];

/// Angles made continuous across the +-180 degree wrap.
fn unwrapped(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let mut shift = 0.0;
    let mut previous: Option<f64> = None;
    points
        .into_iter()
        .map(|(t, a)| {
            if let Some(p) = previous {
                let jump = a + shift - p;
                if jump > 180.0 {
                    shift -= 360.0;
                } else if jump < -180.0 {
                    shift += 360.0;
                }
            }
            previous = Some(a + shift);
            (t, a + shift)
        })
        .collect()
}

/// Writes every plot of `report` into `dir` (created if needed) and returns
/// the files.
pub fn write_all(report: &GraspReport, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    fn named(path: &Path) -> impl FnOnce(std::io::Error) -> std::io::Error + '_ {
        move |e| std::io::Error::new(e.kind(), format!("writing {}: {e}", path.display()))
    }
    std::fs::create_dir_all(dir).map_err(named(dir))?;
    let t = &report.trajectory;
    let mut files = Vec::new();
    let mut write = |name: &str, svg: String| -> std::io::Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, svg).map_err(named(&path))?;
        files.push(path);
        Ok(())
    };
    let joints: Vec<Series<'_>> = (0..3)
        .flat_map(|f| (0..4).map(move |j| (f, j)))
        .map(|(f, j)| Series {
            name: [
                "thumb q0",
                "thumb q1",
                "thumb q2",
                "thumb q3",
                "index q0",
                "index q1",
                "index q2",
                "index q3",
                "middle q0",
                "middle q1",
                "middle q2",
                "middle q3",
            ][4 * f + j],
            points: t.iter().map(|s| (s.t_s, s.joints_deg[f][j])).collect(),
            dashed: j >= 2,
            colour: 4 * f + j,
        })
        .collect();
    write(
        "joints.svg",
        line_chart("Joint angles (truth)", "t (s)", "degrees", &joints),
    )?;
    let solved: Vec<Series<'_>> = (0..6)
        .flat_map(|k| {
            [
                Series {
                    name: [
                        "solved 0", "solved 1", "solved 2", "solved 3", "solved 4", "solved 5",
                    ][k],
                    points: t.iter().map(|s| (s.t_s, s.solved_deg[k])).collect(),
                    dashed: false,
                    colour: k,
                },
                Series {
                    name: "truth",
                    points: t.iter().map(|s| (s.t_s, s.true_solved_deg[k])).collect(),
                    dashed: true,
                    colour: k,
                },
            ]
        })
        .collect();
    write(
        "solved-joints.svg",
        line_chart(
            &format!("Re-solved joints ({}) against the truth", report.unknown),
            "t (s)",
            "degrees",
            &solved,
        ),
    )?;
    let axes = ["x", "y", "z"];
    let position: Vec<Series<'_>> = (0..3)
        .flat_map(|k| {
            [
                Series {
                    name: axes[k],
                    points: t.iter().map(|s| (s.t_s, s.position[k])).collect(),
                    dashed: false,
                    colour: k,
                },
                Series {
                    name: "truth",
                    points: t.iter().map(|s| (s.t_s, s.true_position[k])).collect(),
                    dashed: true,
                    colour: k,
                },
            ]
        })
        .collect();
    write(
        "position.svg",
        line_chart(
            "Object position against the truth",
            "t (s)",
            "mm",
            &position,
        ),
    )?;
    let names = ["pitch", "yaw", "roll"];
    let angles: Vec<Series<'_>> = (0..3)
        .flat_map(|k| {
            [
                Series {
                    name: names[k],
                    points: unwrapped(t.iter().map(|s| (s.t_s, s.angles_deg[k])).collect()),
                    dashed: false,
                    colour: k,
                },
                Series {
                    name: "truth",
                    points: unwrapped(t.iter().map(|s| (s.t_s, s.true_angles_deg[k])).collect()),
                    dashed: true,
                    colour: k,
                },
            ]
        })
        .collect();
    write(
        "orientation.svg",
        line_chart(
            "Object orientation against the truth",
            "t (s)",
            "degrees",
            &angles,
        ),
    )?;
    let errors = vec![
        Series {
            name: "position (mm)",
            points: report
                .per_step
                .iter()
                .map(|e| (e.t_s, e.position_mm))
                .collect(),
            dashed: false,
            colour: 0,
        },
        Series {
            name: "orientation (deg)",
            points: report
                .per_step
                .iter()
                .map(|e| (e.t_s, e.orientation_deg))
                .collect(),
            dashed: false,
            colour: 1,
        },
        Series {
            name: "re-solved (deg)",
            points: report
                .per_step
                .iter()
                .map(|e| (e.t_s, e.joints_deg))
                .collect(),
            dashed: false,
            colour: 2,
        },
    ];
    write(
        "errors.svg",
        line_chart(
            "Errors against the truth",
            "t (s)",
            "mm or degrees",
            &errors,
        ),
    )?;
    let contacts: Vec<Series<'_>> = (0..3)
        .map(|f| Series {
            name: FINGERS[f],
            points: t
                .iter()
                .map(|s| (s.true_contacts[f][0].to_degrees(), s.true_contacts[f][1]))
                .collect(),
            dashed: false,
            colour: f,
        })
        .collect();
    write(
        "contacts.svg",
        line_chart(
            "Contact paths on the object (eta, zeta; the paper's Fig. 14b)",
            "eta (deg; box: mm)",
            "zeta (mm; sphere: rad)",
            &contacts,
        ),
    )?;
    Ok(files)
}
