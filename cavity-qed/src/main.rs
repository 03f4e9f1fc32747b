//! `cavity-qed`: prints steady-state coefficients as CSV, and draws the antinode maps.
//!
//! ```text
//! cavity-qed coefficients --drive 0.3 --g 0.3,0.6,0.85,0.95
//! cavity-qed coefficients --drive 0.3 --points 11
//! cavity-qed coefficients --drive 0.05,0.15,0.3,0.6 --plot fig2b.svg
//! ```

use cavity_qed::liouvillian::Rates;
use cavity_qed::plot::{render, Panel, Series};
use cavity_qed::{
    antinode_map, choose_fock, CoefficientTable, Mode, ParameterError, Parameters, Solver, AMU_KG,
    K_B, TWO_PI_MHZ,
};
use std::process::ExitCode;

const USAGE: &str = "\
usage: cavity-qed trap [--drive N[,N...]] [parameter flags]
         well depth, axial and radial trap frequencies and the T(rho) peak per drive level
       cavity-qed detection [--drive N] [--sensitivity-nm S]
         the detection efficiency giving S nm/sqrt(Hz) (default 20, the paper's) on the side
         of the mode at drive N (default 0.3), for 1 us samples, and the sensitivity of the
         plant's default efficiency
       cavity-qed timing [--drive N] [--g G] [--fock N] [--reps K]
         time one steady state (+ D~ and beta~) and one coefficient table on this machine
       cavity-qed coefficients [--drive N[,N...]] (--g G[,G...] | --points K) [--plot FILE.svg]
                               [--g0-mhz V] [--kappa-mhz V] [--gamma-mhz V]
                               [--cavity-detuning-mhz V] [--probe-detuning-mhz V]
                               [--wavelength-nm V] [--waist-um V] [--mass-amu V] [--fock N]

Prints one CSV row per g/g0 value (SI units) with the header
  g_over_g0,re_a,im_a,abs_a_sq,photons,excited,x_mean,diffusion_s,friction_s2,potential_J
--drive      photons in the empty cavity on resonance, n = (eps/kappa)^2 (default 0.3);
             several levels only together with --plot (the CSV is for one level)
--g          comma-separated g/g0 values (default 0.3,0.6,0.85,0.95)
--points K   K evenly spaced g/g0 in [0, 1] instead of --g
--plot FILE  also write the antinode maps U(rho) and T(rho) (the paper's Fig. 2b) as SVG
rates are given as rate/2pi in MHz; defaults are the paper's (g0, kappa, gamma) = (110, 14.2, 2.6),
detunings wc-wa = -47, wp-wa = -125, lambda = 852.35 nm, w0 = 14 um, m = 132.905 u;
--fock fixes the Fock truncation (checked by convergence; default: chosen by convergence)";

/// A command-line mistake: one line naming the flag, exit code 2.
struct UsageError(String);

fn number(flag: &str, v: &str) -> Result<f64, UsageError> {
    v.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| UsageError(format!("{flag}: `{v}` is not a finite number")))
}

fn list(flag: &str, v: &str) -> Result<Vec<f64>, UsageError> {
    v.split(',').map(|s| number(flag, s)).collect()
}

struct Args {
    params: Parameters,
    drives: Vec<f64>,
    g: Vec<f64>,
    plot: Option<String>,
    command: Command,
}

/// What to do with the parsed parameters.
enum Command {
    /// CSV of the coefficients (and the plot).
    Coefficients,
    /// Time the core; the number of repetitions.
    Timing { reps: usize },
    /// Calibrate the detection efficiency to a position sensitivity \[m/√Hz\].
    Detection { sensitivity: f64 },
    /// Well depth, trap frequencies and transmission peak per drive level.
    Trap,
}

fn parse(argv: &[String]) -> Result<Args, UsageError> {
    let mut it = argv.iter();
    let mut command = match it.next().map(String::as_str) {
        Some("coefficients") => Command::Coefficients,
        Some("timing") => Command::Timing { reps: 2000 },
        Some("detection") => Command::Detection { sensitivity: 20e-9 },
        Some("trap") => Command::Trap,
        Some("-h" | "--help") | None => return Err(UsageError(String::new())),
        Some(other) => {
            return Err(UsageError(format!(
                "unknown command `{other}` (expected coefficients, trap, detection or timing)"
            )))
        }
    };
    let mut p = Parameters::default();
    let mut drives = vec![0.3];
    let mut g: Option<Vec<f64>> = None;
    let mut points: Option<usize> = None;
    let mut plot = None;
    while let Some(flag) = it.next() {
        if flag == "-h" || flag == "--help" {
            return Err(UsageError(String::new()));
        }
        let value = it
            .next()
            .ok_or_else(|| UsageError(format!("{flag}: missing value")))?;
        let mhz = |v: &str| number(flag, v).map(|x| x * TWO_PI_MHZ);
        match flag.as_str() {
            "--drive" => drives = list(flag, value)?,
            "--g" => g = Some(list(flag, value)?),
            "--points" => {
                let k = value.parse::<usize>().ok().filter(|&k| k >= 2);
                points = Some(k.ok_or_else(|| {
                    UsageError(format!("--points: `{value}` is not a whole number >= 2"))
                })?);
            }
            "--plot" => plot = Some(value.clone()),
            "--sensitivity-nm" if matches!(command, Command::Detection { .. }) => {
                let sensitivity = number(flag, value)? * 1e-9;
                if sensitivity <= 0.0 {
                    return Err(UsageError(format!(
                        "--sensitivity-nm: `{value}` must be > 0"
                    )));
                }
                command = Command::Detection { sensitivity };
            }
            "--reps" if matches!(command, Command::Timing { .. }) => {
                let k = value.parse::<usize>().ok().filter(|&k| k >= 1);
                let reps = k.ok_or_else(|| {
                    UsageError(format!("--reps: `{value}` is not a whole number >= 1"))
                })?;
                command = Command::Timing { reps };
            }
            "--g0-mhz" => p.g0 = mhz(value)?,
            "--kappa-mhz" => p.kappa = mhz(value)?,
            "--gamma-mhz" => p.gamma = mhz(value)?,
            "--cavity-detuning-mhz" => p.detuning_cavity = mhz(value)?,
            "--probe-detuning-mhz" => p.detuning_probe = mhz(value)?,
            "--wavelength-nm" => p.wavelength = number(flag, value)? * 1e-9,
            "--waist-um" => p.waist = number(flag, value)? * 1e-6,
            "--mass-amu" => p.mass = number(flag, value)? * AMU_KG,
            "--fock" => {
                let n = value
                    .parse::<usize>()
                    .map_err(|_| UsageError(format!("--fock: `{value}` is not a whole number")))?;
                p.fock_states = Some(n);
            }
            other => return Err(UsageError(format!("unknown flag `{other}` (see --help)"))),
        }
    }
    if g.is_some() && points.is_some() {
        return Err(UsageError("--g and --points: give one or the other".into()));
    }
    let g = match points {
        Some(k) => (0..k).map(|i| i as f64 / (k - 1) as f64).collect(),
        None => g.unwrap_or_else(|| vec![0.3, 0.6, 0.85, 0.95]),
    };
    if let Some(bad) = g.iter().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(UsageError(format!(
            "--g: {bad} is outside [0, 1] (values are g/g0)"
        )));
    }
    if drives.len() > 1 && plot.is_none() && !matches!(command, Command::Trap) {
        return Err(UsageError(
            "--drive: several levels need --plot (the CSV is for one level)".into(),
        ));
    }
    p.validate()?;
    for &d in &drives {
        if let Err(e) = cavity_qed::validate_drive(d) {
            return Err(UsageError(format!("--drive: {e}")));
        }
    }
    Ok(Args {
        params: p,
        drives,
        g,
        plot,
        command,
    })
}

/// A parameter error, as the one-line message naming the flag that sets the parameter.
impl From<ParameterError> for UsageError {
    fn from(e: ParameterError) -> Self {
        UsageError(format!("{}: {e}", flag_of(e.name)))
    }
}

/// The flag that sets a parameter, for error messages.
fn flag_of(name: &str) -> &'static str {
    match name {
        "g0" => "--g0-mhz",
        "kappa" => "--kappa-mhz",
        "gamma" => "--gamma-mhz",
        "detuning_cavity" => "--cavity-detuning-mhz",
        "detuning_probe" => "--probe-detuning-mhz",
        "wavelength" => "--wavelength-nm",
        "waist" => "--waist-um",
        "mass" => "--mass-amu",
        "fock_states" => "--fock",
        _ => "--drive",
    }
}

/// `cavity-qed timing`: wall-clock cost of the physics core, for the README's numbers and
/// the QuTiP comparison script (which times QuTiP in the same run).
fn timing(args: &Args, reps: usize) -> Result<(), UsageError> {
    let p = args.params;
    let drive = args.drives[0];
    let fock = match p.fock_states {
        Some(n) => n,
        None => choose_fock(&p, drive)?.fock_states,
    };
    let g = args.g.first().copied().unwrap_or(0.9) * p.g0;
    let mut solver = Solver::new(fock);
    let r = Rates::new(&p, g, drive);
    solver.solve(&r).expect("nonsingular steady-state system");
    let start = std::time::Instant::now();
    for _ in 0..reps {
        std::hint::black_box(solver.solve(std::hint::black_box(&r)).expect("nonsingular"));
    }
    let per_solve = start.elapsed().as_secs_f64() / reps as f64;
    let start = std::time::Instant::now();
    let table = CoefficientTable::new(
        &Parameters {
            fock_states: None,
            ..p
        },
        drive,
    )?;
    let table_s = start.elapsed().as_secs_f64();
    println!("fock_states,steady_state_with_d_beta_us,table_ms,table_fock_states,table_intervals");
    println!(
        "{fock},{:.3},{:.3},{},{}",
        per_solve * 1e6,
        table_s * 1e3,
        table.fock().fock_states,
        table.intervals()
    );
    Ok(())
}

/// `cavity-qed detection`: the efficiency η giving a position sensitivity on the side of
/// the mode, and the sensitivity the plant's default η gives there.
fn detection(args: &Args, target: f64) -> Result<(), UsageError> {
    use cavity_qed::detection::{calibrate_efficiency, position_sensitivity};
    let p = args.params;
    let drive = args.drives[0];
    let table = CoefficientTable::new(&p, drive)?;
    let cal = calibrate_efficiency(&table, &p, 1e-6, target);
    let eta = cavity_qed::plant::DEFAULT_DETECTION_EFFICIENCY;
    let at_default = position_sensitivity(cal.transmission, cal.slope, p.kappa, eta, 1e-6);
    println!("drive,sensitivity_m_per_rthz,rho_m,transmission,slope_per_m,detection_efficiency,default_efficiency,sensitivity_at_default_m_per_rthz");
    println!(
        "{drive},{target:e},{:e},{:.6},{:e},{:.6},{eta},{at_default:e}",
        cal.rho, cal.transmission, cal.slope, cal.efficiency
    );
    Ok(())
}

/// `cavity-qed trap`: per drive level, the well depth U(g0), the small-amplitude trap
/// frequencies at an antinode, and the peak of T(ρ) there.
///
/// Near the antinode on the axis g ≈ g0 (1 − k²x²/2 − ρ²/w0²), so with U′(g0) = ħ⟨X⟩(g0):
/// ω_axial² = −U′(g0) g0 k²/m and ω_radial² = −2 U′(g0) g0/(m w0²).
fn trap(args: &Args) -> Result<(), UsageError> {
    let p = args.params;
    let mode = Mode::new(&p);
    println!(
        "drive,fock_states,depth_uK,axial_MHz,radial_kHz,rho_peak_m,rho_peak_w0,transmission_peak"
    );
    for &drive in &args.drives {
        let table = CoefficientTable::new(&p, drive)?;
        let c = table.at(p.g0);
        let slope = cavity_qed::HBAR * c.x_mean; // U′(g0) [J s/rad]
        let two_pi = 2.0 * std::f64::consts::PI;
        let axial = (-slope * p.g0 * mode.k * mode.k / p.mass).sqrt() / two_pi;
        let radial = (-2.0 * slope * p.g0 * mode.inv_waist_sq / p.mass).sqrt() / two_pi;
        let map = antinode_map(&mode, &table, 3.0 * p.waist, 30001);
        let peak = map
            .iter()
            .max_by(|a, b| a.transmission.total_cmp(&b.transmission))
            .expect("samples");
        println!(
            "{drive},{},{:.1},{:.3},{:.2},{:e},{:.4},{:.6}",
            table.fock().fock_states,
            -c.potential / K_B * 1e6,
            axial / 1e6,
            radial / 1e3,
            peak.rho,
            peak.rho / p.waist,
            peak.transmission
        );
    }
    Ok(())
}

fn run(args: Args) -> Result<(), UsageError> {
    match args.command {
        Command::Timing { reps } => return timing(&args, reps),
        Command::Detection { sensitivity } => return detection(&args, sensitivity),
        Command::Trap => return trap(&args),
        Command::Coefficients => {}
    }
    let p = args.params;
    let mut tables = Vec::new();
    for &d in &args.drives {
        let t = CoefficientTable::new(&p, d)?;
        tables.push(t);
    }
    if args.drives.len() == 1 {
        let table = &tables[0];
        let fock = table.fock();
        eprintln!(
            "cavity-qed: drive {} photons, {} Fock states ({}; change to N+1: {:.1e})",
            args.drives[0],
            fock.fock_states,
            if fock.automatic {
                "chosen by convergence"
            } else {
                "as given, converged"
            },
            fock.change_to_next
        );
        let mut solver = Solver::new(fock.fock_states);
        let mut out = String::from("g_over_g0,re_a,im_a,abs_a_sq,photons,excited,x_mean,diffusion_s,friction_s2,potential_J\n");
        for &f in &args.g {
            let g = f * p.g0;
            let s = solver
                .solve(&Rates::new(&p, g, args.drives[0]))
                .expect("nonsingular steady-state system");
            out.push_str(&format!(
                "{f},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e}\n",
                s.a.re,
                s.a.im,
                s.abs_a_sq,
                s.photons,
                s.excited,
                s.x_mean,
                s.diffusion,
                s.friction,
                table.potential_at(g)
            ));
        }
        print!("{out}");
    }
    if let Some(file) = &args.plot {
        let mode = Mode::new(&p);
        let rho_max = 2.5 * p.waist;
        let maps: Vec<_> = tables
            .iter()
            .map(|t| antinode_map(&mode, t, rho_max, 400))
            .collect();
        let series = |f: &dyn Fn(&cavity_qed::AntinodeSample) -> f64| -> Vec<Series> {
            tables
                .iter()
                .zip(&maps)
                .map(|(t, m)| Series {
                    label: format!("n = {} photons", t.drive()),
                    points: m.iter().map(|s| (s.rho * 1e6, f(s))).collect(),
                })
                .collect()
        };
        let panels = [
            Panel {
                title: "Effective potential at an antinode".into(),
                x_label: "rho [um]".into(),
                y_label: "U / k_B [mK]".into(),
                series: series(&|s| s.potential / K_B * 1e3),
            },
            Panel {
                title: "Transmission at an antinode".into(),
                x_label: "rho [um]".into(),
                y_label: "T = |<a>|^2 [photons]".into(),
                series: series(&|s| s.transmission),
            },
        ];
        std::fs::write(file, render(&panels))
            .map_err(|e| UsageError(format!("--plot: cannot write `{file}`: {e}")))?;
        eprintln!("cavity-qed: wrote {file}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    match parse(&argv).and_then(run) {
        Ok(()) => ExitCode::SUCCESS,
        Err(UsageError(msg)) if msg.is_empty() => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        Err(UsageError(msg)) => {
            eprintln!("cavity-qed: {msg}");
            ExitCode::from(2)
        }
    }
}
