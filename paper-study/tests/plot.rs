//! `paper_study::plot`: the figure of a run's CSV, and every way a CSV can be wrong.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use paper_study::plot::{plot_csv, Panel, PlotError, PlotOptions, PlotSummary};
use quick_xml::events::Event;

const FULL_HEADER: &str = "time,plant.transmission,plant.rho,plant.rho_dot,plant.y,plant.z,\
controller.transmission_filtered,controller.rho_est,controller.rho_dot_est,\
controller.drive,controller.triggered";

/// A synthetic run in the format `composer run` writes: 1 µs rows, SI units, numbers in
/// Rust's `{}` formatting, booleans 0/1. ρ oscillates about 6 µm with a 50 µs period on
/// a circle-ish orbit; the estimates lag; the trigger fires at row `trigger`.
fn synthetic_csv(rows: usize, trigger: usize) -> String {
    let mut s = String::from(FULL_HEADER);
    s.push('\n');
    let w = 2.0 * std::f64::consts::PI / 50e-6;
    for k in 0..rows {
        let t = k as f64 * 1e-6;
        let rho = 6e-6 + 3e-6 * (w * t).sin();
        let rho_dot = 3e-6 * w * (w * t).cos();
        let theta = 2.0 * std::f64::consts::PI * t / 120e-6;
        let (y, z) = (rho * theta.cos(), rho * theta.sin());
        let tr = 0.3 * (-2.0 * rho * rho / (14e-6f64 * 14e-6)).exp();
        let noisy = tr + 0.05 * ((k * 7919 % 101) as f64 / 50.0 - 1.0);
        let lag = t - 15e-6;
        let rho_est = 6e-6 + 3e-6 * (w * lag).sin();
        let rho_dot_est = 3e-6 * w * (w * lag).cos();
        let triggered = u8::from(k >= trigger);
        let drive = if k < trigger {
            0.05
        } else if (k / 25) % 2 == 0 {
            0.3
        } else {
            0.15
        };
        s.push_str(&format!(
            "{t},{noisy},{rho},{rho_dot},{y},{z},{tr},{rho_est},{rho_dot_est},{drive},{triggered}\n"
        ));
    }
    s
}

/// What the SVG holds: its text, and per stroke colour the number of polylines and
/// their point counts.
#[derive(Debug, Default)]
struct Svg {
    texts: Vec<String>,
    polylines: BTreeMap<String, Vec<usize>>,
    circles: usize,
    size: (f64, f64),
}

/// Parses the whole SVG as XML (any error fails the test).
fn parse_svg(path: &Path) -> Svg {
    let xml = std::fs::read_to_string(path).unwrap();
    let mut reader = quick_xml::Reader::from_str(&xml);
    let mut svg = Svg::default();
    let mut in_text = false;
    let mut saw_root = false;
    loop {
        match reader.read_event() {
            Ok(Event::Eof) => break,
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) => {
                let attr = |name: &str| {
                    e.try_get_attribute(name)
                        .unwrap()
                        .map(|a| a.unescape_value().unwrap().into_owned())
                };
                match e.name().as_ref() {
                    b"svg" => {
                        saw_root = true;
                        svg.size = (
                            attr("width").unwrap().parse().unwrap(),
                            attr("height").unwrap().parse().unwrap(),
                        );
                    }
                    b"text" => in_text = true,
                    b"polyline" => {
                        let points = attr("points").unwrap().split_whitespace().count();
                        svg.polylines
                            .entry(attr("stroke").unwrap())
                            .or_default()
                            .push(points);
                    }
                    b"circle" => svg.circles += 1,
                    _ => {}
                }
            }
            Ok(Event::Text(t)) if in_text => {
                svg.texts.push(t.unescape().unwrap().trim().to_owned());
            }
            Ok(Event::End(e)) if e.name().as_ref() == b"text" => in_text = false,
            Ok(_) => {}
            Err(e) => panic!("{} is not well-formed XML: {e}", path.display()),
        }
    }
    assert!(saw_root, "no <svg> root element");
    svg
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The folder's file names, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Plots `csv` and expects an error; the output must not exist afterwards and nothing
/// but the input may be left in the folder.
fn plot_error(csv: &str) -> (PathBuf, String, PlotError) {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "run.csv", csv);
    let output = dir.path().join("run.svg");
    let err = plot_csv(&input, &output, &PlotOptions::default()).unwrap_err();
    assert!(!output.exists(), "an SVG was left behind after: {err}");
    assert_eq!(listing(dir.path()), ["run.csv"], "after: {err}");
    (input, err.to_string(), err)
}

fn all_series(summary: &PlotSummary) -> Vec<(String, String)> {
    summary
        .panels
        .iter()
        .flat_map(|p| p.series.iter().map(|s| (s.label.clone(), s.color.clone())))
        .collect()
}

#[test]
fn a_full_run_draws_every_panel_with_labels_and_one_line_per_series() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "run.csv", &synthetic_csv(600, 100));
    let output = dir.path().join("run.svg");
    let summary = plot_csv(&input, &output, &PlotOptions::default()).unwrap();

    assert_eq!(summary.rows, 600);
    assert_eq!(
        summary.panel_kinds(),
        [
            Panel::Transmission,
            Panel::Rho,
            Panel::RhoDot,
            Panel::Drive,
            Panel::Plane
        ]
    );
    let trigger = summary.trigger_time.unwrap();
    assert!((trigger - 100e-6).abs() < 1e-15, "{trigger}");
    let columns: Vec<Vec<String>> = summary
        .panels
        .iter()
        .map(|p| p.series.iter().flat_map(|s| s.columns.clone()).collect())
        .collect();
    assert_eq!(
        columns,
        [
            vec!["plant.transmission", "controller.transmission_filtered"],
            vec!["plant.rho", "controller.rho_est"],
            vec!["plant.rho_dot", "controller.rho_dot_est"],
            vec!["controller.drive"],
            vec!["plant.z", "plant.y"],
        ]
    );
    assert_eq!(listing(dir.path()), ["run.csv", "run.svg"]);

    let svg = parse_svg(&output);
    for label in [
        "run.csv",
        "T (photons)",
        "ρ (µm)",
        "dρ/dt (µm/µs)",
        "drive (photons)",
        "time (µs)",
        "z (µm)",
        "y (µm)",
        "T",
        "T filtered",
        "ρ",
        "ρ_est",
        "dρ/dt",
        "(dρ/dt)_est",
        "trajectory",
        "w0 = 14 µm",
        "trigger (100 µs)",
    ] {
        assert!(
            svg.texts.iter().any(|t| t == label),
            "no text `{label}` in {:?}",
            svg.texts
        );
    }
    // The time axis is labelled once, under the bottom panel, and has tick labels.
    assert_eq!(svg.texts.iter().filter(|t| *t == "time (µs)").count(), 1);
    assert!(svg.texts.iter().any(|t| t == "500"), "{:?}", svg.texts);

    // One polyline per series, in its own colour; the series colours are distinct.
    let series = all_series(&summary);
    assert_eq!(series.len(), 9);
    let mut colors: Vec<&String> = series.iter().map(|s| &s.1).collect();
    colors.sort();
    colors.dedup();
    assert_eq!(colors.len(), series.len(), "{series:?}");
    for (label, color) in &series {
        let lines = svg.polylines.get(color).map_or(0, |v| v.len());
        assert_eq!(lines, 1, "series {label} ({color}): {lines} polylines");
    }
    // Each data series has one point per row (the drive, held between rows, two).
    let points = |color: &str| svg.polylines[color][0];
    let color_of = |label: &str| &series.iter().find(|s| s.0 == label).unwrap().1;
    assert_eq!(points(color_of("ρ")), 600);
    assert_eq!(points(color_of("trajectory")), 600);
    assert_eq!(points(color_of("drive")), 2 * 600 - 1);
    // Besides the series, the axes and grid (black, translucent for the grid) and one
    // trigger line in each of the four time panels.
    let others: Vec<(&String, &Vec<usize>)> = svg
        .polylines
        .iter()
        .filter(|(c, _)| *c != "#000000" && !colors.contains(c))
        .collect();
    assert_eq!(others.len(), 1, "{others:?}");
    assert_eq!(others[0].1, &vec![2; 4], "{others:?}");
    // The trigger is marked on the trajectory.
    assert_eq!(svg.circles, 1);
    // Stacked panels and the square plane side by side.
    assert!(svg.size.0 > svg.size.1, "{:?}", svg.size);
}

#[test]
fn columns_are_found_by_suffix_and_missing_panels_are_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("time,\"atom.rho\",atom.vx\n");
    for k in 0..50 {
        let t = k as f64 * 1e-6;
        csv.push_str(&format!("{t},{},{}\r\n", 5e-6 + 1e-7 * k as f64, 0.1));
    }
    let input = write(dir.path(), "rho-only.csv", &csv);
    let output = dir.path().join("rho-only.svg");
    let summary = plot_csv(&input, &output, &PlotOptions::default()).unwrap();
    assert_eq!(summary.rows, 50);
    assert_eq!(summary.panel_kinds(), [Panel::Rho]);
    assert_eq!(summary.panels[0].series[0].columns, ["atom.rho"]);
    assert_eq!(summary.trigger_time, None);

    let svg = parse_svg(&output);
    for label in ["ρ (µm)", "time (µs)", "ρ"] {
        assert!(svg.texts.iter().any(|t| t == label), "{:?}", svg.texts);
    }
    for absent in ["T (photons)", "dρ/dt (µm/µs)", "z (µm)", "drive (photons)"] {
        assert!(!svg.texts.iter().any(|t| t == absent), "{absent}");
    }
    let non_black: usize = svg
        .polylines
        .iter()
        .filter(|(c, _)| *c != "#000000")
        .map(|(_, v)| v.len())
        .sum();
    assert_eq!(non_black, 1, "{:?}", svg.polylines.keys());
    assert_eq!(svg.circles, 0);
}

#[test]
fn the_title_and_the_waist_follow_the_options_and_an_untriggered_run_has_no_trigger_line() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "run.csv", &synthetic_csv(80, 1000));
    let output = dir.path().join("run.svg");
    let options = PlotOptions {
        waist: 12.5e-6,
        title: Some("seed 7 <wait-cycle> & co".into()),
    };
    let summary = plot_csv(&input, &output, &options).unwrap();
    assert_eq!(summary.trigger_time, None);
    let svg = parse_svg(&output);
    assert!(svg.texts.iter().any(|t| t == "seed 7 <wait-cycle> & co"));
    assert!(svg.texts.iter().any(|t| t == "w0 = 12.5 µm"));
    assert!(!svg.texts.iter().any(|t| t.starts_with("trigger")));
    let colors: Vec<String> = all_series(&summary).into_iter().map(|s| s.1).collect();
    let others = svg
        .polylines
        .keys()
        .filter(|c| *c != "#000000" && !colors.contains(c))
        .count();
    assert_eq!(others, 0);
    assert_eq!(svg.circles, 0);
}

#[test]
fn a_second_plot_replaces_the_first_and_an_error_leaves_the_old_figure_intact() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(dir.path(), "good.csv", &synthetic_csv(30, 10));
    let bad = write(dir.path(), "bad.csv", "time,plant.rho\n0,1e-6\n1e-6,oops\n");
    let output = dir.path().join("fig.svg");
    plot_csv(&good, &output, &PlotOptions::default()).unwrap();
    plot_csv(&good, &output, &PlotOptions::default()).unwrap();
    let before = std::fs::read(&output).unwrap();
    plot_csv(&bad, &output, &PlotOptions::default()).unwrap_err();
    assert_eq!(std::fs::read(&output).unwrap(), before);
    assert_eq!(listing(dir.path()), ["bad.csv", "fig.svg", "good.csv"]);
}

#[cfg(unix)]
#[test]
fn the_figure_gets_the_permissions_of_an_ordinary_new_file() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "run.csv", &synthetic_csv(20, 5));
    let output = dir.path().join("run.svg");
    plot_csv(&input, &output, &PlotOptions::default()).unwrap();
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&output), mode(&input));
}

#[test]
fn an_unreadable_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("missing.csv");
    let output = dir.path().join("out.svg");
    let err = plot_csv(&input, &output, &PlotOptions::default()).unwrap_err();
    assert!(matches!(err, PlotError::Read { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.starts_with(&format!("cannot read {}: ", input.display())),
        "{msg}"
    );
    assert!(listing(dir.path()).is_empty());
}

#[test]
fn an_empty_file_has_no_header() {
    for csv in ["", "\n\n"] {
        let (input, msg, err) = plot_error(csv);
        assert!(matches!(err, PlotError::NoHeader { .. }), "{err:?}");
        assert_eq!(
            msg,
            format!(
                "{}: no header line (the file is empty; expected \
                 `time,<component>.<variable>,...`)",
                input.display()
            )
        );
    }
}

#[test]
fn a_bad_header_is_named() {
    for (csv, problem) in [
        (
            "t,plant.rho\n0,1\n",
            "the first column is `t`, expected `time`",
        ),
        (
            "0,1e-6\n1e-6,2e-6\n",
            "the first column is `0`, expected `time`",
        ),
        ("time,plant.rho,,plant.y\n0,1,2,3\n", "column 3 has no name"),
        (
            "time,plant.rho,plant.y,plant.rho\n0,1,2,3\n",
            "column `plant.rho` appears twice (columns 2 and 4)",
        ),
    ] {
        let (input, msg, err) = plot_error(csv);
        assert!(matches!(err, PlotError::BadHeader { .. }), "{err:?}");
        assert_eq!(msg, format!("{}:1: bad header: {problem}", input.display()));
    }
}

#[test]
fn a_header_without_rows_is_an_error() {
    let (input, msg, err) = plot_error("time,plant.rho\n");
    assert!(matches!(err, PlotError::NoRows { .. }), "{err:?}");
    assert_eq!(
        msg,
        format!("{}: no data rows after the header", input.display())
    );
}

#[test]
fn a_non_numeric_cell_is_named_by_line_column_and_text() {
    for (row, column, text) in [
        ("2e-6,abc,0", "plant.rho", "abc"),
        ("2e-6,1e-6,", "plant.rho_dot", ""),
        ("2e-6,NaN,0", "plant.rho", "NaN"),
        ("2e-6,1e-6,inf", "plant.rho_dot", "inf"),
        ("true,1e-6,0", "time", "true"),
    ] {
        let csv = format!("time,plant.rho,plant.rho_dot\n0,1e-6,0\n1e-6,1e-6,0\n{row}\n");
        let (input, msg, err) = plot_error(&csv);
        assert!(
            matches!(err, PlotError::NotNumeric { line: 4, .. }),
            "{err:?}"
        );
        assert_eq!(
            msg,
            format!(
                "{}:4: column `{column}`: `{text}` is not a finite number",
                input.display()
            )
        );
    }
}

#[test]
fn a_ragged_row_is_named_by_line_and_counts() {
    for (row, found) in [("2e-6,1e-6", 2), ("2e-6,1e-6,0,0", 4)] {
        // A blank line is skipped but still counted.
        let csv = format!("time,plant.rho,plant.rho_dot\n0,1e-6,0\n\n{row}\n3e-6,1e-6,0\n");
        let (input, msg, err) = plot_error(&csv);
        assert!(matches!(err, PlotError::Ragged { line: 4, .. }), "{err:?}");
        assert_eq!(
            msg,
            format!(
                "{}:4: {found} cells, but the header has 3 columns",
                input.display()
            )
        );
    }
}

#[test]
fn missing_columns_name_what_was_looked_for_and_what_the_file_has() {
    let (input, msg, err) =
        plot_error("time,plant.y,plant.z,controller.drive,controller.triggered\n0,0,0,0.05,0\n");
    assert!(matches!(err, PlotError::MissingColumns { .. }), "{err:?}");
    assert_eq!(
        msg,
        format!(
            "{}: nothing to plot: no column ends in `.transmission`, `.transmission_ideal`, \
             `.transmission_filtered`, `.rho`, `.rho_est`, `.rho_dot`, `.rho_dot_est`; \
             the file has time, plant.y, plant.z, controller.drive, controller.triggered",
            input.display()
        )
    );
}

#[test]
fn an_unwritable_output_is_named_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "run.csv", &synthetic_csv(20, 5));
    let output = dir.path().join("no-such-folder").join("run.svg");
    let err = plot_csv(&input, &output, &PlotOptions::default()).unwrap_err();
    assert!(matches!(err, PlotError::Write { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.starts_with(&format!("cannot write {}: ", output.display())),
        "{msg}"
    );
    assert_eq!(listing(dir.path()), ["run.csv"]);
}

#[test]
fn the_output_may_not_be_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let csv = synthetic_csv(20, 5);
    let input = write(dir.path(), "run.csv", &csv);
    let same = dir.path().join(".").join("run.csv");
    let err = plot_csv(&input, &same, &PlotOptions::default()).unwrap_err();
    assert!(matches!(err, PlotError::SameFile { .. }), "{err:?}");
    assert_eq!(
        err.to_string(),
        format!(
            "{}: the output is the input file; choose another output",
            same.display()
        )
    );
    assert_eq!(std::fs::read_to_string(&input).unwrap(), csv);
    assert_eq!(listing(dir.path()), ["run.csv"]);
}

#[test]
fn the_waist_must_be_a_positive_length() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "run.csv", &synthetic_csv(20, 5));
    let output = dir.path().join("run.svg");
    for waist in [0.0, -1e-6, f64::NAN, f64::INFINITY] {
        let options = PlotOptions {
            waist,
            ..PlotOptions::default()
        };
        let err = plot_csv(&input, &output, &options).unwrap_err();
        assert!(matches!(err, PlotError::BadWaist { .. }), "{err:?}");
        assert_eq!(
            err.to_string(),
            format!("waist {waist} m: the mode waist must be a positive length in metres")
        );
    }
    assert_eq!(listing(dir.path()), ["run.csv"]);
}
