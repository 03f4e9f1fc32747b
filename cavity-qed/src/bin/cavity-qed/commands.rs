//! The subcommands: each calls the library and formats what it returns.

use crate::args::{self, CoefficientsArgs, Command, DetectionArgs, ShipArgs, TimingArgs, TrapArgs};
use crate::plot::{render, Panel, Series};
use cavity_qed::detection::{calibrate_efficiency, position_sensitivity};
use cavity_qed::liouvillian::Rates;
use cavity_qed::plant::DEFAULT_DETECTION_EFFICIENCY;
use cavity_qed::{
    antinode_map, choose_fock, AntinodeSample, CoefficientTable, Mode, Parameters, Solver, Trap,
    K_B,
};
use cli_support::{print, shown, Failure};
use std::io::{BufWriter, Write};

/// Runs one subcommand.
pub fn run(command: Command) -> Result<(), Failure> {
    match command {
        Command::Coefficients(a) => coefficients(&a),
        Command::Trap(a) => trap(&a),
        Command::Detection(a) => detection(&a),
        Command::Timing(a) => timing(&a),
        Command::Ship(a) => ship(&a),
    }
}

/// `cavity-qed ship`: the tables an FMU carries, for the paper's parameters.
fn ship(a: &ShipArgs) -> Result<(), Failure> {
    let written = cavity_qed::store::write_shipped(
        &a.out,
        &Parameters::default(),
        cavity_qed::DEFAULT_INTERVALS,
    )
    .map_err(|e| Failure::Other(e.to_string()))?;
    eprintln!("cavity-qed: wrote {written} tables to {}", a.out.display());
    Ok(())
}

/// One table per drive level; a parameter error names the flag.
fn tables(
    a: &args::CavityArgs,
    p: &Parameters,
    drives: &[args::Drive],
) -> Result<Vec<CoefficientTable>, Failure> {
    drives
        .iter()
        .map(|d| CoefficientTable::new(p, d.resonant).map_err(|e| a.error(e)))
        .collect()
}

const CSV_HEADER: &str =
    "g_over_g0,re_a,im_a,abs_a_sq,photons,excited,x_mean,diffusion_s,friction_s2,potential_J\n";

/// `cavity-qed coefficients`: the rows are streamed as they are solved.
fn coefficients(a: &CoefficientsArgs) -> Result<(), Failure> {
    let p = a.cavity.parameters()?;
    let drives = args::drives(&a.drive, &p)?;
    let g = a.g_values()?;
    if drives.len() > 1 && a.plot.is_none() {
        return Err(Failure::flag(
            "--drive",
            "several levels need --plot (the CSV is for one level)",
        ));
    }
    if let Some(file) = &a.plot {
        cli_support::check_writable("--plot", file)?;
    }
    let tables = tables(&a.cavity, &p, &drives)?;
    if let [table] = tables.as_slice() {
        let fock = table.fock();
        eprintln!(
            "cavity-qed: drive {} photons ({}; {} on resonance), {} Fock states ({}; change to N+1: {:.1e})",
            drives[0].level,
            p.drive_reference.name(),
            drives[0].resonant,
            fock.fock_states,
            if fock.automatic {
                "chosen by convergence"
            } else {
                "as given, converged"
            },
            fock.change_to_next
        );
        let mut solver = Solver::new(fock.fock_states);
        let mut out = BufWriter::new(std::io::stdout().lock());
        out.write_all(CSV_HEADER.as_bytes())?;
        for &f in &g {
            let g = f * p.g0;
            let s = solver
                .solve(&Rates::new(&p, g, drives[0].resonant))
                .expect("nonsingular steady-state system");
            writeln!(
                out,
                "{f},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e}",
                s.a.re,
                s.a.im,
                s.abs_a_sq,
                s.photons,
                s.excited,
                s.x_mean,
                s.diffusion,
                s.friction,
                table.potential_at(g)
            )?;
        }
        out.flush()?;
    }
    if let Some(file) = &a.plot {
        std::fs::write(file, antinode_plot(&p, &tables)).map_err(|e| {
            Failure::flag("--plot", format!("cannot write `{}`: {e}", file.display()))
        })?;
        eprintln!("cavity-qed: wrote {}", file.display());
    }
    Ok(())
}

/// The paper's Fig. 2b: U(ρ) and T(ρ) at an antinode, one curve per drive level.
fn antinode_plot(p: &Parameters, tables: &[CoefficientTable]) -> String {
    let mode = Mode::new(p);
    let rho_max = 2.5 * p.waist;
    let maps: Vec<_> = tables
        .iter()
        .map(|t| antinode_map(&mode, t, rho_max, 400))
        .collect();
    let series = |f: &dyn Fn(&AntinodeSample) -> f64| -> Vec<Series> {
        tables
            .iter()
            .zip(&maps)
            .map(|(t, m)| Series {
                label: format!("n = {} photons", t.drive()),
                points: m.iter().map(|s| (s.rho * 1e6, f(s))).collect(),
            })
            .collect()
    };
    render(&[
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
    ])
}

/// `cavity-qed trap`: [`Trap::at_antinode`] per drive level.
fn trap(a: &TrapArgs) -> Result<(), Failure> {
    let p = a.cavity.parameters()?;
    let drives = args::drives(&a.drive, &p)?;
    let mut out = String::from(
        "drive,drive_reference,resonant_drive,fock_states,depth_uK,axial_MHz,radial_kHz,rho_peak_m,rho_peak_w0,transmission_peak\n",
    );
    for (d, table) in drives.iter().zip(tables(&a.cavity, &p, &drives)?) {
        let t = Trap::at_antinode(&p, &table);
        out.push_str(&format!(
            "{},{},{},{},{:.1},{:.3},{:.2},{:e},{:.4},{:.6}\n",
            d.level,
            p.drive_reference.name(),
            t.drive,
            t.fock_states,
            t.depth / K_B * 1e6,
            t.axial_frequency.unwrap_or(f64::NAN) / 1e6,
            t.radial_frequency.unwrap_or(f64::NAN) / 1e3,
            t.rho_peak,
            t.rho_peak / p.waist,
            t.transmission_peak
        ));
    }
    print(&out)
}

/// `cavity-qed detection`: the efficiency η giving a position sensitivity on the side of
/// the mode, and the sensitivity the plant's default η gives there.
fn detection(a: &DetectionArgs) -> Result<(), Failure> {
    let p = a.cavity.parameters()?;
    let args::Drive {
        level,
        resonant: drive,
    } = args::drive(a.drive, true, &p)?;
    if a.sensitivity_nm <= 0.0 {
        return Err(Failure::invalid(
            "--sensitivity-nm",
            shown(a.sensitivity_nm),
            "a finite value > 0",
        ));
    }
    let target = a.sensitivity_nm * 1e-9;
    let table = CoefficientTable::new(&p, drive).map_err(|e| a.cavity.error(e))?;
    let cal = calibrate_efficiency(&table, &p, 1e-6, target);
    if !cal.best_sensitivity.is_finite() {
        return Err(Failure::flag(
            "--drive",
            format!("{level} gives no position signal to detect"),
        ));
    }
    if cal.efficiency > 1.0 {
        return Err(Failure::invalid(
            "--sensitivity-nm",
            shown(a.sensitivity_nm),
            format!(
                "at least {:.4} nm/sqrt(Hz), the sensitivity of a perfect detector (efficiency 1) at drive {level}",
                cal.best_sensitivity * 1e9
            ),
        ));
    }
    let eta = DEFAULT_DETECTION_EFFICIENCY;
    let at_default = position_sensitivity(cal.transmission, cal.slope, p.kappa, eta, 1e-6);
    print(&format!(
        "drive,sensitivity_m_per_rthz,rho_m,transmission,slope_per_m,detection_efficiency,default_efficiency,sensitivity_at_default_m_per_rthz\n\
         {level},{target:e},{:e},{:.6},{:e},{:.6},{eta},{at_default:e}\n",
        cal.rho, cal.transmission, cal.slope, cal.efficiency
    ))
}

/// `cavity-qed timing`: wall-clock cost of the physics core, for the README's numbers and
/// the QuTiP comparison script (which times QuTiP in the same run).
fn timing(a: &TimingArgs) -> Result<(), Failure> {
    let p = a.cavity.parameters()?;
    let drive = args::drive(a.drive, false, &p)?.resonant;
    if !(0.0..=1.0).contains(&a.g) {
        return Err(Failure::invalid("--g", shown(a.g), "0 <= g <= 1 (g/g0)"));
    }
    if a.reps == 0 {
        return Err(Failure::invalid("--reps", a.reps, "a whole number >= 1"));
    }
    let fock = match p.fock_states {
        Some(n) => n,
        None => {
            choose_fock(&p, drive)
                .map_err(|e| a.cavity.error(e))?
                .fock_states
        }
    };
    let mut solver = Solver::new(fock);
    let r = Rates::new(&p, a.g * p.g0, drive);
    solver.solve(&r).expect("nonsingular steady-state system");
    let start = std::time::Instant::now();
    for _ in 0..a.reps {
        std::hint::black_box(solver.solve(std::hint::black_box(&r)).expect("nonsingular"));
    }
    let per_solve = start.elapsed().as_secs_f64() / a.reps as f64;
    let start = std::time::Instant::now();
    let automatic = Parameters {
        fock_states: None,
        ..p
    };
    let table = CoefficientTable::new(&automatic, drive).map_err(|e| a.cavity.error(e))?;
    let table_s = start.elapsed().as_secs_f64();
    print(&format!(
        "fock_states,steady_state_with_d_beta_us,table_ms,table_fock_states,table_intervals\n\
         {fock},{:.3},{:.3},{},{}\n",
        per_solve * 1e6,
        table_s * 1e3,
        table.fock().fock_states,
        table.intervals()
    ))
}
