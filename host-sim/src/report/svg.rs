//! SVG drawings for `handctl posture --plot` and `handctl circles --plot`,
//! written by hand (no dependency): millimetres map to user units, y up.

use crate::files::circles::{CircleProblem, CircleReport};
use crate::files::wrap_hand::WrapHand;
use std::fmt::Write as _;

const COLOURS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
];

struct Frame {
    min_x: f64,
    max_x: f64,
    min_y: f64,
    max_y: f64,
}

impl Frame {
    fn new() -> Self {
        Frame {
            min_x: f64::INFINITY,
            max_x: f64::NEG_INFINITY,
            min_y: f64::INFINITY,
            max_y: f64::NEG_INFINITY,
        }
    }
    fn include(&mut self, x: f64, y: f64, r: f64) {
        if x.is_finite() && y.is_finite() {
            self.min_x = self.min_x.min(x - r);
            self.max_x = self.max_x.max(x + r);
            self.min_y = self.min_y.min(y - r);
            self.max_y = self.max_y.max(y + r);
        }
    }
    fn view_box(&self, margin: f64) -> String {
        format!(
            "{:.2} {:.2} {:.2} {:.2}",
            self.min_x - margin,
            -self.max_y - margin,
            self.max_x - self.min_x + 2.0 * margin,
            self.max_y - self.min_y + 2.0 * margin
        )
    }
}

/// Every finger of `hand` at radius `r_mm`, with its virtual circle.
pub fn posture_svg(hand: &WrapHand, r_mm: f64) -> String {
    let mut frame = Frame::new();
    let mut body = String::new();
    for (i, finger) in hand.fingers.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let Ok(posture) = finger.posture(r_mm) else {
            continue;
        };
        let c = posture.centre;
        frame.include(c.x, c.y, r_mm);
        let _ = writeln!(
            body,
            r#"<circle cx="{:.3}" cy="{:.3}" r="{r_mm:.3}" fill="none" stroke="{colour}" stroke-dasharray="2 2" stroke-width="0.4"/>"#,
            c.x, -c.y
        );
        let points: Vec<String> = posture
            .points
            .iter()
            .map(|p| format!("{:.3},{:.3}", p.x, -p.y))
            .collect();
        let _ = writeln!(
            body,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.2"/>"#,
            points.join(" ")
        );
        let thickness = finger.model.phalanges().thickness;
        for (p, t) in posture.points.iter().zip(thickness) {
            frame.include(p.x, p.y, t);
            let _ = writeln!(
                body,
                r#"<circle cx="{:.3}" cy="{:.3}" r="{:.3}" fill="{colour}" fill-opacity="0.15" stroke="{colour}" stroke-width="0.3"/>"#,
                p.x, -p.y, t
            );
        }
        let [.., tip] = posture.points;
        let _ = writeln!(
            body,
            r#"<text x="{:.3}" y="{:.3}" font-size="4" fill="{colour}">{}</text>"#,
            tip.x + 3.0,
            -tip.y,
            finger.name
        );
    }
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"{}\" width=\"800\" height=\"800\">\n\
         <title>{} at R = {r_mm} mm</title>\n{body}</svg>\n",
        frame.view_box(10.0),
        hand.name
    )
}

/// The configuration at its first eq. 3 root (or mid-range) and, below it,
/// the three residuals over R on an asinh scale with their roots marked.
pub fn circles_svg(problem: &CircleProblem, report: &CircleReport) -> String {
    let [lo, hi] = problem.r_range;
    let shown_r = report
        .eq3
        .iter()
        .copied()
        .find(|r| *r > 20.0)
        .unwrap_or((lo + hi) / 2.0);
    let mut out = String::new();
    let width = 900.0;
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="1000" font-family="sans-serif">"#
    );
    let _ = writeln!(
        out,
        "<title>{} circle configuration</title>",
        report.configuration
    );
    // Top: the circles at shown_r, fitted into a 900 x 500 box.
    let circles = problem.circles_at(shown_r);
    let mut frame = Frame::new();
    for c in &circles {
        frame.include(c.centre.x, c.centre.y, c.radius);
    }
    let scale = (860.0 / (frame.max_x - frame.min_x)).min(440.0 / (frame.max_y - frame.min_y));
    let map = |x: f64, y: f64| {
        (
            20.0 + (x - frame.min_x) * scale,
            40.0 + (frame.max_y - y) * scale,
        )
    };
    let _ = writeln!(
        out,
        r#"<text x="20" y="24" font-size="16">{} at R = {shown_r:.2} mm</text>"#,
        report.configuration
    );
    for (i, (c, name)) in circles.iter().zip(problem.names).enumerate() {
        let (x, y) = map(c.centre.x, c.centre.y);
        let colour = COLOURS[i % COLOURS.len()];
        let _ = writeln!(
            out,
            r#"<circle cx="{x:.2}" cy="{y:.2}" r="{:.2}" fill="none" stroke="{colour}" stroke-width="1.5"/><text x="{x:.2}" y="{y:.2}" font-size="14" fill="{colour}">{}</text>"#,
            c.radius * scale,
            name.label()
        );
    }
    // Bottom: residuals.
    let (top, height, left, plot_width) = (520.0, 140.0, 60.0, 800.0);
    let samples = 1200;
    for (k, roots) in [&report.eq3, &report.eq4, &report.eq5]
        .into_iter()
        .enumerate()
    {
        let y0 = top + k as f64 * (height + 20.0);
        let values: Vec<(f64, f64)> = (0..=samples)
            .map(|i| {
                let r = lo + (hi - lo) * i as f64 / samples as f64;
                (r, problem.residuals(r).map_or(f64::NAN, |v| v[k]))
            })
            .collect();
        let finite: Vec<f64> = values
            .iter()
            .map(|v| v.1.abs())
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let mut sorted = finite.clone();
        sorted.sort_by(f64::total_cmp);
        let typical = sorted
            .get(sorted.len() / 2)
            .copied()
            .unwrap_or(1.0)
            .max(1e-300);
        let squash = |v: f64| (v / typical).asinh() / 12.0_f64.asinh();
        let px = |r: f64| left + (r - lo) / (hi - lo) * plot_width;
        let py = |v: f64| y0 + height / 2.0 - squash(v).clamp(-1.0, 1.0) * height / 2.0;
        let _ = writeln!(
            out,
            r##"<rect x="{left}" y="{y0}" width="{plot_width}" height="{height}" fill="none" stroke="#999"/><line x1="{left}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="#999"/><text x="5" y="{:.2}" font-size="13">eq. {}</text>"##,
            y0 + height / 2.0,
            left + plot_width,
            y0 + height / 2.0,
            y0 + height / 2.0,
            k + 3
        );
        let mut path = String::new();
        let mut pen_down = false;
        for (r, v) in values {
            if v.is_finite() {
                let _ = write!(
                    path,
                    "{}{:.2},{:.2} ",
                    if pen_down { "L" } else { "M" },
                    px(r),
                    py(v)
                );
                pen_down = true;
            } else {
                pen_down = false;
            }
        }
        let _ = writeln!(
            out,
            r#"<path d="{path}" fill="none" stroke="{}" stroke-width="1"/>"#,
            COLOURS[k]
        );
        for r in roots {
            let _ = writeln!(
                out,
                r#"<circle cx="{:.2}" cy="{:.2}" r="3" fill="red"/><text x="{:.2}" y="{:.2}" font-size="10">{r:.2}</text>"#,
                px(*r),
                y0 + height / 2.0,
                px(*r) + 2.0,
                y0 + height / 2.0 - 5.0
            );
        }
    }
    let _ = writeln!(
        out,
        r#"<text x="{left}" y="995" font-size="12">R from {lo} to {hi} mm; residuals on an asinh scale; red: roots</text></svg>"#
    );
    out
}

/// One curve of a [`line_chart`].
pub struct Series<'a> {
    /// Legend text.
    pub name: &'a str,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed (e.g. the truth under an estimate).
    pub dashed: bool,
    /// Colour index.
    pub colour: usize,
}

/// A line chart with axes, ticks and a legend, 720 x 360 user units.
pub fn line_chart(title: &str, x_label: &str, y_label: &str, series: &[Series<'_>]) -> String {
    let (w, h, left, right, top, bottom) = (720.0, 360.0, 60.0, 200.0, 30.0, 40.0);
    let points = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0.is_nan() || x0 >= x1 {
        x1 = x0 + 1.0;
    }
    if y0.is_nan() || y0 >= y1 {
        y0 -= 0.5;
        y1 = y0 + 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let sx = |x: f64| left + (x - x0) / (x1 - x0) * (w - left - right);
    let sy = |y: f64| top + (y1 - y) / (y1 - y0) * (h - top - bottom);
    let mut out = format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}" font-family="sans-serif" font-size="11">
<rect width="{w}" height="{h}" fill="white"/>
<text x="{:.1}" y="18" text-anchor="middle" font-size="13">{title}</text>
<rect x="{left}" y="{top}" width="{:.1}" height="{:.1}" fill="none" stroke="#444"/>
"##,
        (left + w - right) / 2.0,
        w - left - right,
        h - top - bottom
    );
    for k in 0..=4 {
        let fx = x0 + (x1 - x0) * f64::from(k) / 4.0;
        let fy = y0 + (y1 - y0) * f64::from(k) / 4.0;
        let _ = writeln!(
            out,
            r##"<text x="{:.1}" y="{:.1}" text-anchor="middle">{fx:.3}</text><text x="{:.1}" y="{:.1}" text-anchor="end">{fy:.3}</text><line x1="{left}" x2="{:.1}" y1="{:.1}" y2="{:.1}" stroke="#ddd"/>"##,
            sx(fx),
            h - bottom + 14.0,
            left - 4.0,
            sy(fy) + 4.0,
            w - right,
            sy(fy),
            sy(fy)
        );
    }
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{x_label}</text><text x="14" y="{:.1}" transform="rotate(-90 14 {:.1})" text-anchor="middle">{y_label}</text>"#,
        (left + w - right) / 2.0,
        h - 6.0,
        (top + h - bottom) / 2.0,
        (top + h - bottom) / 2.0
    );
    for (i, s) in series.iter().enumerate() {
        let colour = COLOURS[s.colour % COLOURS.len()];
        let path: Vec<String> = s
            .points
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|&(x, y)| format!("{:.2},{:.2}", sx(x), sy(y)))
            .collect();
        let dash = if s.dashed {
            r#" stroke-dasharray="4 3""#
        } else {
            ""
        };
        let _ = writeln!(
            out,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.2"{dash}/>"#,
            path.join(" ")
        );
        let ly = top + 14.0 * i as f64 + 8.0;
        let _ = writeln!(
            out,
            r#"<line x1="{:.1}" x2="{:.1}" y1="{ly:.1}" y2="{ly:.1}" stroke="{colour}" stroke-width="1.5"{dash}/><text x="{:.1}" y="{:.1}">{}</text>"#,
            w - right + 8.0,
            w - right + 28.0,
            w - right + 32.0,
            ly + 4.0,
            s.name
        );
    }
    out.push_str("</svg>\n");
    out
}
