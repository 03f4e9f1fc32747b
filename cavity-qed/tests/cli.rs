//! The `cavity-qed` command line: output format and error handling.

use cli_support::Outcome;
use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let o = Outcome::of(env!("CARGO_BIN_EXE_cavity-qed"), args);
    (o.code, o.stdout, o.stderr)
}

#[test]
fn prints_the_documented_csv() {
    let (code, out, _) = run(&["coefficients", "--drive", "0.3", "--g", "0.3,0.6,0.85,0.95"]);
    assert_eq!(code, 0);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "g_over_g0,re_a,im_a,abs_a_sq,photons,excited,x_mean,diffusion_s,friction_s2,potential_J"
    );
    assert_eq!(lines.len(), 5);
    for (line, g) in lines[1..].iter().zip(["0.3", "0.6", "0.85", "0.95"]) {
        let cols: Vec<&str> = line.split(',').collect();
        assert_eq!(cols.len(), 10);
        assert_eq!(cols[0], g);
        let v: Vec<f64> = cols.iter().map(|c| c.parse().unwrap()).collect();
        assert!(
            (v[3] - (v[1] * v[1] + v[2] * v[2])).abs() < 1e-15,
            "abs_a_sq = |a|^2"
        );
        assert!(v[7] > 0.0 && v[9] < 0.0, "D̃ > 0, U < 0");
    }
    let (code, out, _) = run(&["coefficients", "--points", "5"]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().nth(1).unwrap().split(',').next().unwrap(), "0");
    assert_eq!(out.lines().count(), 6);
}

#[test]
fn bad_flags_get_one_line_naming_them_and_exit_2() {
    for (args, needle) in [
        (vec!["coefficients", "--drive", "abc"], "--drive"),
        (vec!["coefficients", "--drive", "-1"], "--drive"),
        (vec!["coefficients", "--kappa-mhz", "-3"], "--kappa-mhz"),
        (vec!["coefficients", "--waist-um", "0"], "--waist-um"),
        (vec!["coefficients", "--g", "1.5"], "--g"),
        (vec!["coefficients", "--points", "1"], "--points"),
        (vec!["coefficients", "--fock", "3"], "--fock"),
        (vec!["coefficients", "--bogus", "1"], "--bogus"),
        (vec!["coefficients", "--drive"], "--drive"),
        (vec!["nonsense"], "nonsense"),
        // Too many rows to solve (and, before the bound, to hold in memory).
        (vec!["coefficients", "--points", "1000000000"], "--points"),
        (
            vec!["coefficients", "--g", "0.1", "--points", "3"],
            "--points",
        ),
        // An unreachable sensitivity, and nothing to detect at zero drive (η = inf).
        (
            vec!["detection", "--sensitivity-nm", "1e-9"],
            "--sensitivity-nm",
        ),
        (
            vec!["detection", "--sensitivity-nm", "0"],
            "--sensitivity-nm",
        ),
        (vec!["detection", "--drive", "0"], "--drive"),
        // Flags another subcommand has are not silently ignored.
        (vec!["trap", "--plot", "x.svg"], "--plot"),
        (vec!["timing", "--plot", "x.svg"], "--plot"),
        (vec!["detection", "--g", "0.5"], "--g"),
        (vec!["detection", "--points", "5"], "--points"),
        // A repeated flag is an error, not "the last one wins".
        (
            vec!["coefficients", "--drive", "0.3", "--drive", "0.05"],
            "--drive",
        ),
        (
            vec!["trap", "--waist-um", "14", "--waist-um", "15"],
            "--waist-um",
        ),
        (vec!["timing", "--reps", "0"], "--reps"),
        (vec!["timing", "--g", "2"], "--g"),
        (
            vec!["coefficients", "--plot", "/nonexistent-dir/x.svg"],
            "--plot",
        ),
    ] {
        eprintln!("{args:?}");
        Outcome::of(env!("CARGO_BIN_EXE_cavity-qed"), &args).assert_usage_error(needle);
    }
}

#[test]
fn plot_writes_an_svg_with_one_curve_per_drive_and_panel() {
    let file = std::env::temp_dir().join(format!("cavity-qed-plot-{}.svg", std::process::id()));
    let (code, _, err) = run(&[
        "coefficients",
        "--drive",
        "0.05,0.3",
        "--plot",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(&file).unwrap();
    std::fs::remove_file(&file).ok();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<polyline").count(), 4);
}

#[test]
fn trap_reports_deeper_stiffer_wells_for_stronger_drives() {
    let (code, out, err) = run(&["trap", "--drive", "0.05,0.3"]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "drive,drive_reference,resonant_drive,fock_states,depth_uK,axial_MHz,radial_kHz,rho_peak_m,rho_peak_w0,transmission_peak"
    );
    let row = |i: usize| -> Vec<f64> {
        lines[i]
            .split(',')
            .enumerate()
            .map(|(k, c)| if k == 1 { 0.0 } else { c.parse().unwrap() })
            .collect()
    };
    let (weak, strong) = (row(1), row(2));
    // On resonance the resonant drive is the drive as given.
    assert_eq!((weak[0], weak[2]), (0.05, 0.05));
    assert!(lines[1].contains(",resonance,"));
    for col in [4, 5, 6] {
        assert!(
            strong[col] > weak[col] && weak[col] > 0.0,
            "column {col}: {weak:?} vs {strong:?}"
        );
    }
    // The transmission peaks off axis, inside the waist.
    assert!(weak[8] > 0.2 && weak[8] < 0.5, "rho_peak/w0 = {}", weak[8]);
}

#[test]
fn trap_reads_the_levels_at_the_probe_frequency_when_asked() {
    let (code, out, err) = run(&["trap", "--drive", "0.3", "--drive-reference", "probe"]);
    assert_eq!(code, 0, "{err}");
    let row: Vec<&str> = out.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(&row[..2], ["0.3", "probe"]);
    // n_probe = n kappa^2/(kappa^2 + dcp^2) with (kappa, dcp)/2pi = (14.2, 78) MHz.
    let resonant: f64 = row[2].parse().unwrap();
    let expected = 0.3 * (14.2f64.powi(2) + 78f64.powi(2)) / 14.2f64.powi(2);
    assert!(
        (resonant / expected - 1.0).abs() < 1e-12,
        "{resonant} vs {expected}"
    );
    // The same drive given on resonance is the same trap.
    let (_, same, _) = run(&["trap", "--drive", row[2]]);
    let same: Vec<&str> = same.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(&row[3..], &same[3..]);
    // Beyond the converged range: the error gives the range in the probe's own count.
    let (code, _, err) = run(&["trap", "--drive", "0.7", "--drive-reference", "probe"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--drive: 0.7 is invalid")
            && err.contains("0.641589 photons at the probe frequency"),
        "{err}"
    );
    let (code, _, err) = run(&["trap", "--drive-reference", "detuned"]);
    assert_eq!(code, 2);
    assert!(err.contains("[possible values: resonance, probe]"), "{err}");
}

#[test]
fn detection_calibrates_the_efficiency_for_a_sensitivity() {
    let (code, out, err) = run(&["detection", "--sensitivity-nm", "20"]);
    assert_eq!(code, 0, "{err}");
    let v: Vec<f64> = out
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    // A 4× larger sensitivity target needs a smaller efficiency.
    let (_, out4, _) = run(&["detection", "--sensitivity-nm", "80"]);
    let v4: Vec<f64> = out4
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    assert!(
        v4[5] < v[5] && v[5] > 0.0 && v[5] <= 1.0,
        "{} vs {}",
        v4[5],
        v[5]
    );
    // The default efficiency is better than 20 nm/√Hz, and reported as such.
    assert!(v[6] > v[5] && v[7] < 20e-9);
}

#[test]
fn errors_are_in_the_flags_own_units() {
    for (args, expected) in [
        (
            vec!["coefficients", "--mass-amu", "-5"],
            "--mass-amu: -5 is invalid",
        ),
        (
            vec!["coefficients", "--kappa-mhz", "-1"],
            "--kappa-mhz: -1 is invalid",
        ),
        (vec!["trap", "--waist-um", "0"], "--waist-um: 0 is invalid"),
        (
            vec!["detection", "--sensitivity-nm", "1e-9"],
            "--sensitivity-nm: 1e-9 is invalid",
        ),
    ] {
        Outcome::of(env!("CARGO_BIN_EXE_cavity-qed"), &args).assert_usage_error(expected);
    }
}

#[test]
fn every_subcommand_has_its_help_with_defaults_and_there_is_a_version() {
    for (command, needles) in [
        (
            "coefficients",
            vec!["--drive", "[default: 0.3]", "--points", "--plot"],
        ),
        ("trap", vec!["--drive", "--waist-um", "[default: 14]"]),
        ("detection", vec!["--sensitivity-nm", "[default: 20]"]),
        ("timing", vec!["--reps", "[default: 2000]", "--fock"]),
    ] {
        let (code, out, _) = run(&[command, "--help"]);
        assert_eq!(code, 0, "{command}");
        for n in needles {
            assert!(out.contains(n), "{command} --help lacks {n}:\n{out}");
        }
    }
    let (code, out, _) = run(&["--version"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("cavity-qed "), "{out}");
    // No subcommand: the help, and a failure.
    let (code, _, err) = run(&[]);
    assert_eq!(code, 2);
    assert!(err.contains("coefficients"), "{err}");
}

#[test]
fn a_reader_that_stops_early_is_not_an_error() {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_cavity-qed"))
        .args(["coefficients", "--points", "3000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read the header line only, then close the pipe (as `| head -1` does).
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 16];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
