//! The report's figures (SVG): the M and M′ distributions of the sets side by side
//! (Figs. 9 and 10a), the 2D survival curves (Fig. 10b), ρ period against amplitude with
//! the potential's curve (Fig. 3b), and the period distribution.

use super::analysis::values;
use super::orbit::RadialPotential;
use super::plan::PAPER_RHO_PERIOD;
use super::Reproduction;
use cavity_qed::CoefficientTable;
use plotters::prelude::*;
use std::path::Path;

type Drawn = Result<(), String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Line colours of the series, in order.
const COLOURS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// Distributions of one quantity as step lines of the fraction of atoms per bin, on
/// common bins up to the 98th percentile of all values (the tail is summed into the
/// last bin).
fn distributions(
    path: &Path,
    title: &str,
    x_label: &str,
    series: &[(String, Vec<f64>)],
    bins: usize,
) -> Drawn {
    let all: Vec<f64> = series.iter().flat_map(|s| s.1.iter().copied()).collect();
    let hi = crate::stats::quantile(&all, 0.98).max(1e-9);
    let hi = if hi.is_finite() { hi } else { 1.0 };
    let width = hi / bins as f64;
    let fractions: Vec<Vec<f64>> = series
        .iter()
        .map(|(_, v)| {
            let mut c = vec![0.0; bins];
            for &x in v {
                c[((x.max(0.0) / width) as usize).min(bins - 1)] += 1.0;
            }
            let n = v.len().max(1) as f64;
            c.iter().map(|k| k / n).collect()
        })
        .collect();
    let top = fractions
        .iter()
        .flatten()
        .copied()
        .fold(0.0, f64::max)
        .max(1e-3);
    let root = SVGBackend::new(path, (760, 460)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..hi, 0.0..top * 1.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("fraction of atoms per bin")
        .draw()
        .map_err(err)?;
    for (k, ((name, v), f)) in series.iter().zip(&fractions).enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let mut points = vec![(0.0, 0.0)];
        for (i, &y) in f.iter().enumerate() {
            points.push((i as f64 * width, y));
            points.push(((i + 1) as f64 * width, y));
        }
        points.push((hi, 0.0));
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(err)?
            .label(format!("{name} (n = {})", v.len()))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Kaplan–Meier survival of the triggered atoms against time from the trigger.
fn survival(path: &Path, title: &str, series: &[(String, Vec<(f64, bool)>)]) -> Drawn {
    let end = series
        .iter()
        .flat_map(|s| s.1.iter().map(|d| d.0))
        .fold(0.0, f64::max)
        .max(1e-6)
        * 1e3;
    let root = SVGBackend::new(path, (760, 460)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..end, (1e-3..1.05).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("time from the trigger (ms)")
        .y_desc("fraction still trapped")
        .draw()
        .map_err(err)?;
    for (k, (name, dwells)) in series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        // On the log axis the curve stops at its floor, 1e-3.
        let points: Vec<(f64, f64)> = crate::stats::kaplan_meier(dwells)
            .into_iter()
            .map(|(t, s)| (t * 1e3, s.max(1e-3)))
            .collect();
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(err)?
            .label(format!("{name} (n = {})", dwells.len()))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Fig. 3b: each measured cycle's period against its amplitude (peak to trough), with
/// the potential's period of orbits through the axis (L = 0), whose ρ amplitude is the
/// orbit's radius.
fn period_amplitude(path: &Path, r: &Reproduction) -> Drawn {
    let root = SVGBackend::new(path, (760, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let max_a = r
        .periods
        .sets
        .iter()
        .flat_map(|s| s.cycles.iter().map(|c| c.amplitude() * 1e6))
        .fold(1.0, f64::max)
        .min(30.0);
    let max_p = r
        .periods
        .sets
        .iter()
        .flat_map(|s| s.cycles.iter().map(|c| c.period * 1e6))
        .collect::<Vec<_>>();
    let max_p = crate::stats::quantile(&max_p, 0.99).max(100.0);
    let max_p = if max_p.is_finite() { max_p } else { 300.0 };
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "ρ period against amplitude (2D, constant drive)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..max_a, 0.0..max_p)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("amplitude ρmax − ρmin (µm)")
        .y_desc("period, maximum to maximum (µs)")
        .draw()
        .map_err(err)?;
    let p = r.reading.cavity();
    for (k, s) in r.periods.sets.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(s.cycles.iter().map(|c| {
                Circle::new(
                    (c.amplitude() * 1e6, c.period * 1e6),
                    1,
                    colour.mix(0.35).filled(),
                )
            }))
            .map_err(err)?
            .label(format!("{} at {} (n = {} cycles)", s.id, s.level, s.n))
            .legend(move |(x, y)| Circle::new((x + 8, y), 3, colour.filled()));
        let table = CoefficientTable::new(&p, s.resonant_drive).map_err(err)?;
        let u = RadialPotential::new(&p, &table);
        let curve: Vec<(f64, f64)> = (1..=120)
            .filter_map(|i| {
                let a = max_a * i as f64 / 120.0;
                u.period(0.0, a * 1e-6).map(|t| (a, t * 1e6))
            })
            .filter(|&(_, t)| t <= max_p)
            .collect();
        chart
            .draw_series(LineSeries::new(curve, colour.stroke_width(2)))
            .map_err(err)?
            .label(format!("potential at {}, L = 0", s.level))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
    }
    chart
        .draw_series(LineSeries::new(
            [
                (0.0, PAPER_RHO_PERIOD * 1e6),
                (max_a, PAPER_RHO_PERIOD * 1e6),
            ],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?
        .label("the paper's ~50 µs")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Writes every figure of the report into `out`.
pub fn write_all(out: &Path, r: &Reproduction) -> Drawn {
    let pooled = |ids: &[&str], quantity: &str| -> Vec<f64> {
        r.sets
            .iter()
            .filter(|s| ids.contains(&s.set.id))
            .flat_map(|s| values(quantity, s.set.group, &s.rows))
            .collect()
    };
    let named =
        |ids: &[&str], name: &str, quantity: &str| (name.to_string(), pooled(ids, quantity));
    distributions(
        &out.join("fig9_m.svg"),
        "M in 3D: closed loop against open loop (Fig. 9)",
        "M = σ²(15–215 µs) / σ²(415–615 µs)",
        &[
            named(&["C1", "C2"], "C1+C2 closed loop", "m"),
            named(&["O1", "O2"], "O1+O2 open loop 45 µs", "m"),
            named(&["O3", "O4"], "O3+O4 open loop 35 µs", "m"),
            named(&["N3"], "N3 naive", "m"),
            named(&["P3"], "P3 perfect sensing", "m"),
            named(&["M3"], "M3 model-based", "m"),
        ],
        25,
    )?;
    distributions(
        &out.join("fig10a_m_prime.svg"),
        "M′ in 2D (Fig. 10a)",
        "M′ = σ²(15–215 µs) / σ²(1015–1215 µs)",
        &[
            named(&["W2"], "W2 closed loop", "m_prime"),
            named(&["E2"], "E2 constant exhi", "m_prime"),
            named(&["H2"], "H2 constant hi", "m_prime"),
            named(&["L2"], "L2 open loop 40 µs", "m_prime"),
            named(&["N2"], "N2 naive", "m_prime"),
            named(&["P2"], "P2 perfect sensing", "m_prime"),
            named(&["M2"], "M2 model-based", "m_prime"),
        ],
        25,
    )?;
    let dwells = |id: &str| -> (String, Vec<(f64, bool)>) {
        let s = r
            .sets
            .iter()
            .find(|s| s.set.id == id)
            .expect("a planned set");
        (
            format!("{id} {}", s.set.label),
            s.rows
                .iter()
                .filter(|x| x.trigger_time.is_some())
                .filter_map(|x| x.dwell_time.map(|d| (d, x.escape_reason == "stop_time")))
                .collect(),
        )
    };
    survival(
        &out.join("fig10b_survival.svg"),
        "Atoms still trapped in 2D (Fig. 10b)",
        &["W2", "E2", "H2", "L2", "N2", "P2", "M2"].map(dwells),
    )?;
    period_amplitude(&out.join("fig3b_period.svg"), r)
}
