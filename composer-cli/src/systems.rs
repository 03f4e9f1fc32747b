//! The subcommands on system files: `run`, `check`, `list`, and `plot` of a run's CSV.

use crate::args::{
    EnsembleArgs, ExportFmuArgs, ExportSspArgs, PlotArgs, ReproduceArgs, RunArgs, SystemArgs,
};
use cli_support::{check_writable, print, Failure};
use composer::run::{run_to_file, RunOptions};
use cosim_master::fmus::FmuCache;
use cosim_master::Scheme;
use cosim_system::{self as system, SearchPath, System};
use model_description::{Causality, Value, VarKind};
use std::io::IsTerminal;
use std::path::PathBuf;

/// Diagnostics as the terminal shows them (colour only on a terminal).
fn rendered(d: &system::Diagnostics) -> String {
    d.render(std::io::stderr().is_terminal())
}

/// A loaded system, and the unpacked SSP archive its FMUs are in (if it came from one),
/// kept until the run is done.
pub struct Loaded {
    system: System,
    _archive: Option<cosim_system::ssp_import::Imported>,
}

impl std::ops::Deref for Loaded {
    type Target = System;
    fn deref(&self) -> &System {
        &self.system
    }
}

impl std::ops::DerefMut for Loaded {
    fn deref_mut(&mut self) -> &mut System {
        &mut self.system
    }
}

/// Loads the system with its `--set` overrides; prints its warnings.
fn load(a: &SystemArgs) -> Result<Loaded, Failure> {
    load_with(a, &a.set)
}

/// Loads the system (a `.mo` file, or an `.ssp` archive) with the overrides `set` (one
/// point of a sweep).
pub fn load_with(a: &SystemArgs, set: &[String]) -> Result<Loaded, Failure> {
    let (mut s, ssp) = if cosim_system::ssp_import::is_ssp(&a.system) {
        let imported = cosim_system::ssp_import::import(&a.system).map_err(Failure::usage)?;
        for note in &imported.notes {
            eprintln!("composer: note: {note}");
        }
        (imported.system.clone(), Some(imported))
    } else {
        let catalog = SearchPath::standard(&a.system, &a.fmu_path);
        let s = system::load(&a.system, &catalog).map_err(|d| Failure::Usage(rendered(&d)))?;
        (s, None)
    };
    for assignment in set {
        s.set(assignment)
            .map_err(|d| Failure::Usage(rendered(&d)))?;
    }
    if !s.warnings.is_empty() && !a.quiet {
        eprint!("{}", rendered(&s.warnings));
    }
    Ok(Loaded {
        system: s,
        _archive: ssp,
    })
}

/// `composer run`.
pub fn run(a: &RunArgs) -> Result<(), Failure> {
    let mut system = load(&a.system)?;
    if let Some(t) = a.stop_time {
        let e = &mut system.experiment;
        if t <= e.start_time {
            return Err(Failure::invalid(
                "--stop-time",
                t,
                format!(
                    "a time after the start time {}",
                    readable::seconds(e.start_time)
                ),
            ));
        }
        e.stop_time = t;
    }
    if let Some(tol) = a.tolerance {
        if tol <= 0.0 {
            return Err(Failure::invalid(
                "--tolerance",
                tol,
                "a relative tolerance > 0",
            ));
        }
        system.experiment.tolerance = Some(tol);
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.system.system.with_extension("csv"));
    check_writable("--out", &out)?;
    composer::sink::Format::of(&out).map_err(|m| Failure::flag("--out", m))?;
    let options = RunOptions {
        scheme: if a.jacobi {
            Scheme::Jacobi
        } else {
            Scheme::GaussSeidel
        },
        record: a.record.clone(),
        end_reports: vec![std::sync::Arc::new(paper_study::trigger::Trigger)],
    };
    let columns = composer::record::columns(&system, &options.record).map_err(Failure::usage)?;
    if columns.is_empty() && !a.system.quiet {
        eprintln!(
            "composer: warning: nothing is recorded: no component of `{}` has an output, so \
             {} will hold the time column alone; name what to record with --record \
             component.variable,... (any variable: locals and parameters too)",
            system.name,
            out.display()
        );
    }
    let mut cache = FmuCache::default();
    let summary = run_to_file(&system, &mut cache, &options, &out).map_err(|e| match e {
        composer::run::RunError::Record { .. } => Failure::Usage(e.to_string()),
        other => Failure::Other(other.to_string()),
    })?;
    print(&format!(
        "{}: {summary}; wrote {}\n",
        system.name,
        out.display()
    ))
}

/// `composer export-ssp`.
pub fn export_ssp(a: &ExportSspArgs) -> Result<(), Failure> {
    let s = load(&a.system)?;
    check_writable("--out", &a.out)?;
    cosim_system::ssp::export(&s, &a.out).map_err(Failure::other)?;
    print(&format!(
        "{}: wrote {} ({} components, {} connections)\n",
        s.name,
        a.out.display(),
        s.components.len(),
        s.connections.len()
    ))?;
    let enumerations: Vec<String> = s
        .components
        .iter()
        .flat_map(|c| {
            c.start_values
                .iter()
                .filter(|v| matches!(v.value, Value::Enumeration { .. }))
                .map(move |v| format!("{}.{}", c.name, v.name))
        })
        .collect();
    if !enumerations.is_empty() && !a.system.quiet {
        eprintln!(
            "composer: note: {} enumeration start value(s) ({}) are written as \
             ssv:Enumeration, which libcosim and Ecos do not read; for them, export with FMUs \
             whose enumerations are Integers (this project's: `cargo xtask fmu \
             --integer-enums`, then --fmu-path target/fmu/integer-enums)",
            enumerations.len(),
            enumerations.join(", ")
        );
    }
    Ok(())
}

/// `composer export-fmu`.
pub fn export_fmu(a: &ExportFmuArgs) -> Result<(), Failure> {
    let s = load(&a.system)?;
    check_writable("--out", &a.out)?;
    let binary = match &a.binary {
        Some(b) => b.clone(),
        None => std::env::current_exe()
            .map_err(Failure::other)?
            .with_file_name("libfmu_composite.so"),
    };
    let options = composite::ExportOptions {
        scheme: if a.jacobi {
            Scheme::Jacobi
        } else {
            Scheme::GaussSeidel
        },
        variables: (!a.expose.is_empty()).then(|| a.expose.clone()),
        binary,
    };
    let e = composite::export(&s, &options, &a.out).map_err(Failure::Usage)?;
    if !a.system.quiet {
        for n in &e.notes {
            eprintln!("composer: note: {n}");
        }
    }
    print(&format!(
        "{}: wrote {} ({} components, {} variables, GUID {}; FMU states {})\n",
        s.name,
        a.out.display(),
        s.components.len(),
        e.variables,
        e.guid,
        if e.fmu_state {
            "served"
        } else {
            "not served: an FMU inside serves none"
        }
    ))
}

/// `composer check`.
pub fn check(a: &SystemArgs) -> Result<(), Failure> {
    let s = load(a)?;
    let e = s.experiment;
    print(&format!(
        // The experiment's values exact: a script may read them back (as
        // examples/python/closed_loop.py does).
        "{}: ok: {} components, {} connections, {} steps of {:e} s from {} s to {} s{}\n",
        s.name,
        s.components.len(),
        s.connections.len(),
        e.steps(),
        e.interval,
        e.start_time,
        e.stop_time,
        if s.warnings.is_empty() {
            String::new()
        } else {
            format!(", {} warnings", s.warnings.len())
        }
    ))
}

/// `composer list`.
pub fn list(a: &SystemArgs) -> Result<(), Failure> {
    let s = load(a)?;
    let mut out = String::new();
    for c in &s.components {
        let md = &c.model;
        let fmi3 = c.fmi_version.starts_with("3.");
        out.push_str(&format!(
            "{} : {} ({}; FMI {}, modelIdentifier {}, modelName {:?})\n",
            c.name,
            c.type_name,
            c.fmu.display(),
            c.fmi_version,
            md.model_identifier,
            md.model_name
        ));
        out.push_str(
            "  variable                  causality            type         unit    start\n",
        );
        for v in &c.model.variables {
            if v.causality == Causality::Independent {
                continue;
            }
            // The type as the FMU's standard names it (FMI 3.0: Float64, Int32).
            let standard = |k: &VarKind| {
                if fmi3 {
                    k.fmi3_type_name()
                } else {
                    k.type_name()
                }
            };
            let (ty, unit) = match &v.kind {
                k @ VarKind::Real { unit, .. } => {
                    (standard(k).to_string(), unit.clone().unwrap_or_default())
                }
                VarKind::Enumeration { type_name, .. } => (type_name.clone(), String::new()),
                k => (standard(k).to_string(), String::new()),
            };
            let set = c.start_values.iter().find(|sv| sv.name == v.name);
            let start = match (set, &v.kind) {
                (Some(sv), _) => format!("{} (set)", sv.value),
                (None, VarKind::Real { start: Some(x), .. }) => x.to_string(),
                (None, VarKind::Integer { start: Some(x), .. }) => x.to_string(),
                (None, VarKind::Boolean { start: Some(b) }) => b.to_string(),
                (None, VarKind::String { start: Some(s) }) => format!("{s:?}"),
                (
                    None,
                    VarKind::Enumeration {
                        type_name,
                        start: Some(x),
                        ..
                    },
                ) => c
                    .model
                    .enumeration(type_name)
                    .and_then(|e| e.items.iter().find(|i| i.value == *x))
                    .map_or(x.to_string(), |i| i.name.clone()),
                _ => String::new(),
            };
            out.push_str(&format!(
                "  {:<25} {:<20} {:<12} {:<7} {}\n",
                v.name,
                v.causality.as_str(),
                ty,
                unit,
                start
            ));
        }
    }
    print(&out)
}

/// `composer plot`.
pub fn plot(a: &PlotArgs) -> Result<(), Failure> {
    let out: PathBuf = a.out.clone().unwrap_or_else(|| a.csv.with_extension("svg"));
    if !(a.waist_um.is_finite() && a.waist_um > 0.0) {
        return Err(Failure::invalid(
            "--waist-um",
            a.waist_um,
            "a length > 0 in um",
        ));
    }
    let options = paper_study::plot::PlotOptions {
        waist: a.waist_um * 1e-6,
        title: a.title.clone(),
    };
    let summary = paper_study::plot::plot_csv(&a.csv, &out, &options).map_err(Failure::other)?;
    let panels: Vec<String> = summary
        .panel_kinds()
        .iter()
        .map(|p| p.to_string())
        .collect();
    print(&format!(
        "wrote {} ({} rows; panels: {})\n",
        out.display(),
        summary.rows,
        panels.join(", ")
    ))
}

/// `composer ensemble`: one ensemble, or one per point of a sweep; all drops, or one
/// shard's.
pub fn ensemble(a: &EnsembleArgs) -> Result<(), Failure> {
    if a.drops == 0 {
        return Err(Failure::invalid("--drops", 0, "a whole number >= 1"));
    }
    let jobs = a.jobs()?;
    let points = composer::sweep::expand(&a.system.set).map_err(Failure::usage)?;
    let selected: Vec<usize> = match a.point {
        Some(p) if (p as usize) < points.len() => vec![p as usize],
        Some(p) => {
            return Err(Failure::invalid(
                "--point",
                p,
                format!("a point of the sweep, 0..{}", points.len() - 1),
            ))
        }
        None => (0..points.len()).collect(),
    };
    let text = std::fs::read_to_string(&a.system.system)
        .map_err(|e| Failure::Other(format!("{}: {e}", a.system.system.display())))?;
    // Every point's system loads before any drop runs: a mistake in the last point's
    // value is found at once, not after hours.
    let systems = points
        .iter()
        .map(|p| load_with(&a.system, &p.assignments))
        .collect::<Result<Vec<_>, _>>()?;
    let sweep = points.len() > 1;
    if sweep {
        composer::sweep::write_layout(&a.out, &points).map_err(Failure::other)?;
    }
    let mut table = Vec::new();
    let mut columns = String::new();
    for &i in &selected {
        let p = &points[i];
        let mut out = if sweep {
            a.out.join(composer::sweep::folder(&points, p))
        } else {
            a.out.clone()
        };
        if let Some(shard) = a.shard {
            out = out.join(shard.folder());
        }
        if sweep {
            eprintln!(
                "composer: sweep point {}/{}: {}",
                p.index + 1,
                points.len(),
                p.swept.join(" ")
            );
        }
        let (lines, reported) = one_ensemble(a, &systems[i], &text, &p.assignments, &out, jobs)?;
        print(&lines)?;
        if let Some(r) = reported {
            columns = r.sweep_columns;
            table.push((
                p.clone(),
                composer::sweep::folder(&points, p),
                r.sweep_cells,
            ));
        }
    }
    if sweep && table.len() == points.len() {
        let path =
            composer::sweep::write_table(&a.out, &columns, &table).map_err(Failure::other)?;
        print(&format!(
            "wrote {} ({} points)\n",
            path.display(),
            points.len()
        ))?;
    }
    Ok(())
}

/// Runs one ensemble (or one shard of it) into `out` and writes its report; returns the
/// lines to print and the summary (none for a shard: `composer merge` writes the report).
fn one_ensemble(
    a: &EnsembleArgs,
    system: &System,
    text: &str,
    overrides: &[String],
    out: &std::path::Path,
    jobs: usize,
) -> Result<(String, Option<crate::study::Reported>), Failure> {
    // A shard's task may run for the first time or again after a failure: with
    // --resume it starts afresh where nothing was written yet.
    let resume = a.resume && (a.shard.is_none() || out.join("ensemble.json").exists());
    let study = crate::study::Study::of(system)?;
    let spec = composer::ensemble::Spec {
        drops: a.drops,
        seed: a.seed,
        jobs,
        out: out.to_path_buf(),
        resume,
        shard: a.shard,
        trajectories: a.trajectories,
    };
    let bar = progress_bar(a.drops);
    let start = std::time::Instant::now();
    let (manifest, header, rows) = study
        .run(system, text, overrides, &spec, &|done, total| {
            bar(done, total)
        })
        .map_err(|e| match e {
            composer::ensemble::EnsembleError::System(m)
            | composer::ensemble::EnsembleError::Resume(m) => Failure::Usage(m),
            other => Failure::Other(other.to_string()),
        })?;
    let wall = start.elapsed().as_secs_f64();
    if let Some(shard) = a.shard {
        let range = manifest.range();
        let tally = crate::study::tally(&header, &rows)?;
        let lines = format!(
            "{}: shard {}/{}: drops {}..{} (seeds {}..{}), {jobs} jobs, {wall:.1} s, {tally}\n\
             wrote {}/drops.csv; when every shard is done: composer merge {}\n",
            system.name,
            shard.index,
            shard.count,
            range.start,
            range.end,
            a.seed + range.start,
            a.seed + range.end.max(1) - 1,
            out.display(),
            out.parent().map_or(out, |p| p).display()
        );
        return Ok((lines, None));
    }
    let reported = crate::study::report(out, &manifest, &header, &rows)?;
    let trajectories = if a.trajectories > 0 {
        format!(
            "wrote {}/trajectories/ (drops 0..{})\n",
            out.display(),
            a.trajectories.min(a.drops)
        )
    } else {
        String::new()
    };
    let lines = format!(
        "{}: {} drops (seeds {}..{}), {jobs} jobs, {wall:.1} s\n{}{trajectories}",
        system.name,
        a.drops,
        a.seed,
        a.seed + a.drops - 1,
        reported.lines
    );
    Ok((lines, Some(reported)))
}

/// Progress: a bar with rate and ETA on a terminal, a plain line every 10 % otherwise.
fn progress_bar(total: u64) -> Box<dyn Fn(u64, u64) + Sync> {
    if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(total);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} drops  {per_sec}  ETA {eta}",
            )
            .expect("a valid template"),
        );
        Box::new(move |done, _| {
            bar.set_position(done);
            if done == total {
                bar.finish_and_clear();
            }
        })
    } else {
        let step = (total / 10).max(1);
        Box::new(move |done, total| {
            if done % step == 0 || done == total {
                eprintln!("composer: {done}/{total} drops");
            }
        })
    }
}

/// `composer reproduce`.
pub fn reproduce(a: &ReproduceArgs) -> Result<(), Failure> {
    if !(a.fraction > 0.0 && a.fraction <= 1.0) {
        return Err(Failure::invalid(
            "--fraction",
            a.fraction,
            "a fraction in (0, 1]",
        ));
    }
    let jobs = crate::args::checked_jobs(a.jobs)?;
    if !a.examples.join("WaitCycle3D.mo").exists() {
        return Err(Failure::Usage(format!(
            "--examples {}: no WaitCycle3D.mo there; give the folder of the example systems",
            a.examples.display()
        )));
    }
    let command: Vec<String> = std::env::args()
        .skip(1)
        .map(|s| if s.contains(' ') { format!("'{s}'") } else { s })
        .collect();
    let options = paper_study::reproduce::Options {
        examples: a.examples.clone(),
        fmu_path: a.fmu_path.clone(),
        data: a.data.clone(),
        out: a.out.clone(),
        jobs,
        fraction: a.fraction,
        resume: a.resume,
        readings: a.reading.iter().fold(Vec::new(), |mut v, &d| {
            let reading = paper_study::reproduce::plan::Reading::of(d);
            if !v.contains(&reading) {
                v.push(reading);
            }
            v
        }),
        command: format!("composer {}", command.join(" ")),
        revision: a.revision.clone(),
    };
    let start = std::time::Instant::now();
    let r = paper_study::reproduce::run(options, &|step| {
        eprintln!("composer: [{:6.1} s] {step}", start.elapsed().as_secs_f64())
    })
    .map_err(Failure::other)?;
    let path = paper_study::reproduce::write(&r).map_err(Failure::other)?;
    print(&format!(
        "wrote {} ({} readings, {} data sets, {:.1} min)\n",
        path.display(),
        r.len(),
        r.iter().map(|x| x.sets.len()).sum::<usize>(),
        r.iter().map(|x| x.wall).sum::<f64>() / 60.0
    ))
}

/// `composer merge`: the shards of an ensemble, or of every point of a sweep.
pub fn merge(a: &crate::args::MergeArgs) -> Result<(), Failure> {
    let one = |dir: &std::path::Path| -> Result<crate::study::Reported, Failure> {
        let merged = composer::merge::merge(dir).map_err(Failure::usage)?;
        let manifest = &merged.manifest;
        let r = crate::study::report(dir, manifest, &merged.header, &merged.rows)?;
        print(&format!(
            "{}: merged {} drops (seeds {}..{})\n{}",
            manifest.system,
            manifest.drops,
            manifest.seed,
            manifest.seed + manifest.drops - 1,
            r.lines
        ))?;
        Ok(r)
    };
    match composer::sweep::read_layout(&a.dir).map_err(Failure::usage)? {
        None => one(&a.dir).map(|_| ()),
        Some(layout) => {
            let mut table = Vec::new();
            let mut columns = String::new();
            for p in &layout.points {
                eprintln!(
                    "composer: sweep point {}: {}",
                    p.point.index,
                    p.point.swept.join(" ")
                );
                let r = one(&a.dir.join(&p.folder))?;
                columns = r.sweep_columns;
                table.push((p.point.clone(), p.folder.clone(), r.sweep_cells));
            }
            let path =
                composer::sweep::write_table(&a.dir, &columns, &table).map_err(Failure::other)?;
            print(&format!(
                "wrote {} ({} points)\n",
                path.display(),
                table.len()
            ))
        }
    }
}
