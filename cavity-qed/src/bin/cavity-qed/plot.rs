//! A small dependency-free SVG line chart: enough for the paper's Fig. 2b (U(ρ) and T(ρ)
//! at an antinode for several drive levels) and similar figures.

use std::fmt::Write;

/// One curve: a label and its points (x, y).
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points in data units.
    pub points: Vec<(f64, f64)>,
}

/// One panel: axis labels and curves.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// X-axis label.
    pub x_label: String,
    /// Y-axis label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
}

const COLOURS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf",
];

/// "Nice" tick positions covering \[lo, hi\].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-300);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Renders panels stacked vertically into an SVG document.
pub fn render(panels: &[Panel]) -> String {
    let (w, ph) = (720.0, 340.0);
    let (ml, mr, mt, mb) = (80.0, 20.0, 40.0, 50.0);
    let mut svg = String::new();
    let total_h = ph * panels.len() as f64;
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{total_h}" viewBox="0 0 {w} {total_h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (pi, panel) in panels.iter().enumerate() {
        let y0 = pi as f64 * ph;
        let pts = panel.series.iter().flat_map(|s| s.points.iter());
        let (mut xlo, mut xhi, mut ylo, mut yhi) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(x, y) in pts {
            if x.is_finite() && y.is_finite() {
                xlo = xlo.min(x);
                xhi = xhi.max(x);
                ylo = ylo.min(y);
                yhi = yhi.max(y);
            }
        }
        // An empty or degenerate range (no finite points, or all equal) gets unit width.
        if !xlo.is_finite() || xhi <= xlo {
            (xlo, xhi) = (
                if xlo.is_finite() { xlo } else { 0.0 },
                if xlo.is_finite() { xlo + 1.0 } else { 1.0 },
            );
        }
        if !ylo.is_finite() || yhi <= ylo {
            (ylo, yhi) = (
                if ylo.is_finite() { ylo } else { 0.0 },
                if ylo.is_finite() { ylo + 1.0 } else { 1.0 },
            );
        }
        let pad = 0.05 * (yhi - ylo);
        let (ylo, yhi) = (ylo - pad, yhi + pad);
        let (px0, px1, py0, py1) = (ml, w - mr, y0 + ph - mb, y0 + mt);
        let sx = |x: f64| px0 + (x - xlo) / (xhi - xlo) * (px1 - px0);
        let sy = |y: f64| py0 + (y - ylo) / (yhi - ylo) * (py1 - py0);
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" font-size="14" text-anchor="middle">{}</text>"#,
            (px0 + px1) / 2.0,
            y0 + 22.0,
            escape(&panel.title)
        );
        let _ = writeln!(
            svg,
            r#"<rect x="{px0}" y="{py1}" width="{}" height="{}" fill="none" stroke="black"/>"#,
            px1 - px0,
            py0 - py1
        );
        for t in ticks(xlo, xhi) {
            let x = sx(t);
            let _ = writeln!(
                svg,
                r##"<line x1="{x}" y1="{py0}" x2="{x}" y2="{py1}" stroke="#ddd"/><text x="{x}" y="{}" text-anchor="middle">{}</text>"##,
                py0 + 16.0,
                fmt_tick(t)
            );
        }
        for t in ticks(ylo, yhi) {
            let y = sy(t);
            let _ = writeln!(
                svg,
                r##"<line x1="{px0}" y1="{y}" x2="{px1}" y2="{y}" stroke="#ddd"/><text x="{}" y="{}" text-anchor="end">{}</text>"##,
                px0 - 6.0,
                y + 4.0,
                fmt_tick(t)
            );
        }
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            (px0 + px1) / 2.0,
            py0 + 38.0,
            escape(&panel.x_label)
        );
        let _ = writeln!(
            svg,
            r#"<text transform="translate({},{}) rotate(-90)" text-anchor="middle">{}</text>"#,
            px0 - 58.0,
            (py0 + py1) / 2.0,
            escape(&panel.y_label)
        );
        for (si, s) in panel.series.iter().enumerate() {
            let colour = COLOURS[si % COLOURS.len()];
            let path: Vec<String> = s
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|&(x, y)| format!("{:.2},{:.2}", sx(x), sy(y)))
                .collect();
            let _ = writeln!(
                svg,
                r#"<polyline fill="none" stroke="{colour}" stroke-width="2" points="{}"/>"#,
                path.join(" ")
            );
            let ly = py1 + 16.0 + 16.0 * si as f64;
            let _ = writeln!(
                svg,
                r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{colour}" stroke-width="2"/><text x="{}" y="{}">{}</text>"#,
                px1 - 150.0,
                px1 - 125.0,
                px1 - 120.0,
                ly + 4.0,
                escape(&s.label)
            );
        }
    }
    svg.push_str("</svg>\n");
    svg
}

fn fmt_tick(t: f64) -> String {
    let s = format!("{t:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}
