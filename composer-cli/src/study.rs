//! What an ensemble computes: the paper's drops ([`paper_study::drops::Drops`]) for a
//! system with its feedback controller and atom-cavity plant, and every output's last
//! value ([`composer::final_values::FinalValues`]) for any other system. The report of
//! a folder follows the header of its `drops.csv`.

use cli_support::Failure;
use composer::ensemble::{run_ensemble, EnsembleError, Manifest, Row, Spec};
use composer::final_values::FinalValues;
use cosim_system::System;
use paper_study::drops::{parse_rows, Drops, HEADER};
use std::path::Path;

/// The observer of one ensemble.
#[derive(Debug)]
pub enum Study {
    Drops(Drops),
    Final(FinalValues),
}

impl Study {
    /// The study of `system`: the paper's drops if it has the paper's components.
    pub fn of(system: &System) -> Result<Study, Failure> {
        match Drops::new(system) {
            Ok(d) => Ok(Study::Drops(d)),
            Err(_) => FinalValues::new(system, &[])
                .map(Study::Final)
                .map_err(Failure::usage),
        }
    }

    /// Runs the ensemble; returns its manifest and rows in drop order.
    pub fn run(
        &self,
        system: &System,
        text: &str,
        overrides: &[String],
        spec: &Spec,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Manifest, String, Vec<Row>), EnsembleError> {
        use composer::ensemble::Observer;
        match self {
            Study::Drops(d) => run_ensemble(system, text, overrides, spec, d, progress)
                .map(|(m, r)| (m, d.header(), r)),
            Study::Final(f) => run_ensemble(system, text, overrides, spec, f, progress)
                .map(|(m, r)| (m, f.header(), r)),
        }
    }
}

/// A written report: the lines to print, and the point's cells of `sweep.csv`.
#[derive(Debug)]
pub struct Reported {
    pub lines: String,
    pub sweep_columns: String,
    pub sweep_cells: String,
}

/// The one-line tally of a shard's rows.
pub fn tally(header: &str, rows: &[Row]) -> Result<String, Failure> {
    if header == HEADER {
        let drops = parse_rows(rows).map_err(Failure::other)?;
        let n = drops.iter().filter(|r| r.trigger_time.is_some()).count();
        return Ok(format!("{n} triggered"));
    }
    let early = rows
        .iter()
        .filter(|r| r.text.split(',').nth(2).is_some_and(|b| !b.is_empty()))
        .count();
    Ok(format!("{early} ended early"))
}

/// Writes the report of the ensemble in `dir` (`summary.json`, and the paper's figures
/// for its drops).
pub fn report(
    dir: &Path,
    manifest: &Manifest,
    header: &str,
    rows: &[Row],
) -> Result<Reported, Failure> {
    if header == HEADER {
        let drops = parse_rows(rows).map_err(Failure::other)?;
        let s = paper_study::report::write(dir, manifest, &drops).map_err(Failure::other)?;
        return Ok(Reported {
            lines: statistics(&s, dir),
            sweep_columns: paper_study::report::SWEEP_COLUMNS.into(),
            sweep_cells: paper_study::report::sweep_cells(&s),
        });
    }
    let s = composer::final_values::report(dir, manifest, header, rows).map_err(Failure::other)?;
    let mut lines = format!("ended early:      {} of {}\n", s.ended_early, s.runs);
    let mut columns = String::from("runs,ended_early");
    let mut cells = format!("{},{}", s.runs, s.ended_early);
    for c in &s.columns {
        let se = c
            .standard_error
            .map_or(String::new(), |e| format!(" ± {}", readable::number(e)));
        lines.push_str(&format!(
            "{}: mean {}{se}, {} .. {}\n",
            c.name,
            readable::number(c.mean),
            readable::number(c.min),
            readable::number(c.max)
        ));
        columns.push_str(&format!(",mean_{0},mean_{0}_se", c.name));
        cells.push_str(&format!(
            ",{:e},{}",
            c.mean,
            c.standard_error.map_or(String::new(), |e| format!("{e:e}"))
        ));
    }
    lines.push_str(&format!(
        "wrote {}/drops.csv, summary.json\n",
        dir.display()
    ));
    Ok(Reported {
        lines,
        sweep_columns: columns,
        sweep_cells: cells,
    })
}

/// The paper's summary lines: triggers, dwell, lifetime, M and M′, and the files written.
fn statistics(s: &paper_study::report::Summary, out: &Path) -> String {
    let us = |x: &paper_study::report::Stat| match (x.mean, x.standard_error) {
        (Some(m), Some(e)) => format!("{:.1} ± {:.1} us", m * 1e6, e * 1e6),
        (Some(m), None) => format!("{:.1} us", m * 1e6),
        _ => "-".into(),
    };
    let plain = |x: &paper_study::report::Stat| match (x.mean, x.standard_error) {
        (Some(m), Some(e)) => format!("{m:.3} ± {e:.3} (n = {})", x.n),
        (Some(m), None) => format!("{m:.3} (n = {})", x.n),
        _ => format!("- (n = {})", x.n),
    };
    format!(
        "triggered:        {} ({:.1} %)\n\
         dwell >= 615 us:  {}\n\
         mean dwell:       {}\n\
         lifetime:         {} ({} losses)\n\
         mean M:           {}\n\
         mean M':          {}\n\
         wrote {}/drops.csv, summary.json, m.svg, m_prime.svg, dwell.svg, survival.svg\n",
        s.triggers,
        100.0 * s.trigger_fraction.mean.unwrap_or(0.0),
        s.dwell_ge_615us,
        us(&s.mean_dwell_s),
        us(&s.lifetime_s.estimate),
        s.lifetime_s.losses,
        plain(&s.mean_m),
        plain(&s.mean_m_prime),
        out.display()
    )
}
