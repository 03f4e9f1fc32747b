//! An ensemble's statistics and figures, from its rows: `summary.json`, histograms of M,
//! M′ and the dwell times, and the survival curve of the trapped atoms (SVG).

use crate::drops::DropRow;
use crate::stats::{estimate, fraction, lifetime, Estimate};
use composer::ensemble::Manifest;
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// Mean, its standard error and the number of values (JSON: `null` when undefined).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stat {
    pub mean: Option<f64>,
    pub standard_error: Option<f64>,
    pub n: usize,
}

impl From<Estimate> for Stat {
    fn from(e: Estimate) -> Self {
        let finite = |x: f64| x.is_finite().then_some(x);
        Stat {
            mean: finite(e.mean),
            standard_error: finite(e.standard_error),
            n: e.n,
        }
    }
}

/// The exponential lifetime with an approximate 95 % interval, τ·exp(±1.96/√k) for k
/// losses (the maximum-likelihood estimate's log is close to normal with standard error
/// 1/√k).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Lifetime {
    pub estimate: Stat,
    pub losses: usize,
    pub ci95: Option<(f64, f64)>,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    #[serde(flatten)]
    pub ensemble: Manifest,
    pub triggers: usize,
    pub trigger_fraction: Stat,
    /// Triggered atoms that stayed ≥ 615 µs (the end of M's late window).
    pub dwell_ge_615us: usize,
    pub mean_dwell_s: Stat,
    pub lifetime_s: Lifetime,
    pub mean_m: Stat,
    pub mean_m_prime: Stat,
    /// E(late) − E(early) of the atoms with an M, and with an M′ \[J\].
    pub energy_change_m_j: Stat,
    pub energy_change_m_prime_j: Stat,
}

/// The statistics of `rows`.
pub fn summarize(manifest: &Manifest, rows: &[DropRow]) -> Summary {
    let triggered: Vec<&DropRow> = rows.iter().filter(|r| r.trigger_time.is_some()).collect();
    let dwells: Vec<(f64, bool)> = triggered
        .iter()
        .filter_map(|r| r.dwell_time.map(|d| (d, r.escape_reason == "stop_time")))
        .collect();
    let dwell_values: Vec<f64> = dwells.iter().map(|d| d.0).collect();
    let life = lifetime(&dwells);
    let losses = dwells.iter().filter(|d| !d.1).count();
    let values = |f: &dyn Fn(&DropRow) -> Option<f64>| -> Vec<f64> {
        triggered.iter().filter_map(|r| f(r)).collect()
    };
    let de = |late: &dyn Fn(&DropRow) -> Option<f64>| values(&|r| Some(late(r)? - r.energy_early?));
    Summary {
        ensemble: manifest.clone(),
        triggers: triggered.len(),
        trigger_fraction: fraction(triggered.len(), rows.len()).into(),
        dwell_ge_615us: dwell_values.iter().filter(|d| **d >= 615e-6).count(),
        mean_dwell_s: estimate(&dwell_values).into(),
        lifetime_s: Lifetime {
            estimate: life.into(),
            losses,
            ci95: (losses > 0 && life.mean.is_finite()).then(|| {
                let k = 1.96 / (losses as f64).sqrt();
                (life.mean * (-k).exp(), life.mean * k.exp())
            }),
        },
        mean_m: estimate(&values(&|r| r.m)).into(),
        mean_m_prime: estimate(&values(&|r| r.m_prime)).into(),
        energy_change_m_j: estimate(&de(&|r| r.energy_late)).into(),
        energy_change_m_prime_j: estimate(&de(&|r| r.energy_late_prime)).into(),
    }
}

type DrawResult = Result<(), String>;

fn draw_err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A histogram of `values` (in display units) with `bins` equal bins.
fn histogram(path: &Path, title: &str, x_label: &str, values: &[f64], bins: usize) -> DrawResult {
    let root = SVGBackend::new(path, (720, 440)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (lo, hi) = if values.is_empty() {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u32; bins];
    for &v in values {
        let i = (((v - lo) / width) as usize).min(bins - 1);
        counts[i] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0).max(1);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{title} (n = {})", values.len()),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(lo..hi, 0u32..top + top / 10 + 1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("drops")
        .draw()
        .map_err(draw_err)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = lo + i as f64 * width;
            Rectangle::new([(x0, 0), (x0 + width, c)], BLUE.mix(0.6).filled())
        }))
        .map_err(draw_err)?;
    root.present().map_err(draw_err)
}

/// The fraction of triggered atoms still trapped against time from the trigger.
fn survival(path: &Path, dwells: &[(f64, bool)]) -> DrawResult {
    let root = SVGBackend::new(path, (720, 440)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let mut d: Vec<(f64, bool)> = dwells.to_vec();
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    let end = d.last().map_or(1.0, |x| x.0 * 1e6).max(1.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Still trapped after the trigger (n = {})", d.len()),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..end, 0.0..1.05)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("time from the trigger (µs)")
        .y_desc("fraction trapped")
        .draw()
        .map_err(draw_err)?;
    // A censored atom is one still trapped at the stop time.
    let points: Vec<(f64, f64)> = crate::stats::kaplan_meier(&d)
        .into_iter()
        .map(|(t, s)| (t * 1e6, s))
        .collect();
    chart
        .draw_series(LineSeries::new(points, &BLUE))
        .map_err(draw_err)?;
    root.present().map_err(draw_err)
}

/// Writes `summary.json` and the figures into `dir`; returns the summary.
pub fn write(dir: &Path, manifest: &Manifest, rows: &[DropRow]) -> Result<Summary, ReportError> {
    write_files(dir, manifest, rows).map_err(ReportError)
}

/// The report's files that could not be written or drawn.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ReportError(pub String);

fn write_files(dir: &Path, manifest: &Manifest, rows: &[DropRow]) -> Result<Summary, String> {
    let summary = summarize(manifest, rows);
    let json = serde_json::to_string_pretty(&summary).map_err(draw_err)? + "\n";
    let path = dir.join("summary.json");
    std::fs::write(&path, json).map_err(|e| format!("{}: {e}", path.display()))?;
    let triggered: Vec<&DropRow> = rows.iter().filter(|r| r.trigger_time.is_some()).collect();
    let ms: Vec<f64> = triggered.iter().filter_map(|r| r.m).collect();
    let mps: Vec<f64> = triggered.iter().filter_map(|r| r.m_prime).collect();
    let dwells: Vec<(f64, bool)> = triggered
        .iter()
        .filter_map(|r| r.dwell_time.map(|d| (d, r.escape_reason == "stop_time")))
        .collect();
    let dwell_us: Vec<f64> = dwells.iter().map(|d| d.0 * 1e6).collect();
    histogram(
        &dir.join("m.svg"),
        "Figure of merit M = σ²(15–215 µs) / σ²(415–615 µs)",
        "M",
        &ms,
        30,
    )?;
    histogram(
        &dir.join("m_prime.svg"),
        "Figure of merit M′ = σ²(15–215 µs) / σ²(1015–1215 µs)",
        "M′",
        &mps,
        30,
    )?;
    histogram(
        &dir.join("dwell.svg"),
        "Dwell time from the trigger",
        "dwell (µs)",
        &dwell_us,
        40,
    )?;
    survival(&dir.join("survival.svg"), &dwells)?;
    Ok(summary)
}

/// The columns the paper's statistics add to a sweep's `sweep.csv`.
pub const SWEEP_COLUMNS: &str = "drops,triggers,dwell_ge_615us,mean_dwell_s,mean_dwell_se_s,\
                                 lifetime_s,lifetime_ci95_lo_s,lifetime_ci95_hi_s,mean_m,\
                                 mean_m_se,n_m,mean_m_prime,mean_m_prime_se,n_m_prime";

/// The cells of [`SWEEP_COLUMNS`] for one point's summary.
pub fn sweep_cells(s: &Summary) -> String {
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:e}"));
    let ci = s.lifetime_s.ci95;
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        s.ensemble.drops,
        s.triggers,
        s.dwell_ge_615us,
        opt(s.mean_dwell_s.mean),
        opt(s.mean_dwell_s.standard_error),
        opt(s.lifetime_s.estimate.mean),
        opt(ci.map(|c| c.0)),
        opt(ci.map(|c| c.1)),
        opt(s.mean_m.mean),
        opt(s.mean_m.standard_error),
        s.mean_m.n,
        opt(s.mean_m_prime.mean),
        opt(s.mean_m_prime.standard_error),
        s.mean_m_prime.n,
    )
}
