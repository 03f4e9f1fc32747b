//! The command line: one clap struct per subcommand, each with only the flags it uses,
//! and their validation into library values, with errors in the flags' own units.

use cavity_qed::params::DriveReference;
use cavity_qed::params::MAX_DRIVE;
use cavity_qed::{ParameterError, Parameters, AMU_KG, TWO_PI_MHZ};
use clap::{Args, Parser, Subcommand};
use cli_support::{finite, finite_list, shown, Failure, List};

/// Steady states of the atom-cavity system of Lynn, Birnbaum & Kimble (2005) and what
/// follows from them
///
/// Rates are given as rate/2pi in MHz, defaults are the paper's parameters. A bad flag
/// gets one line naming it and exit status 2.
#[derive(Debug, Parser)]
#[command(name = "cavity-qed", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Steady-state coefficients over g/g0 as CSV, and the antinode maps as SVG
    ///
    /// One CSV row per g/g0 with the header
    /// g_over_g0,re_a,im_a,abs_a_sq,photons,excited,x_mean,diffusion_s,friction_s2,potential_J
    /// in SI units (x_mean = <a+ s + s+ a>, diffusion D~ [s], friction beta~ [s^2],
    /// potential U(g) [J]); the Fock truncation used is reported on stderr. --plot also
    /// draws U(rho) and T(rho) at an antinode for every drive level (the paper's Fig. 2b).
    Coefficients(CoefficientsArgs),
    /// Well depth, trap frequencies and the transmission peak per drive level
    ///
    /// One CSV row per drive level: the well depth U(g0), the small-amplitude axial and
    /// radial trap frequencies at an antinode, and where T(rho) peaks there.
    Trap(TrapArgs),
    /// The detection efficiency that gives a position sensitivity
    ///
    /// The overall detection efficiency that gives the target position sensitivity on
    /// the side of the mode (where T(rho) falls fastest) for 1 us samples, and the
    /// sensitivity of the plant's default efficiency there.
    Detection(DetectionArgs),
    /// Time the physics core on this machine
    ///
    /// Times one steady state (with D~ and beta~) and the build of one coefficient table.
    Timing(TimingArgs),
    /// Write the coefficient tables an FMU ships in its resources
    ///
    /// The paper's parameters at the default 300 g-intervals: every node of the drive
    /// surface (the paper's levels under both readings among them), as table-store files
    /// (cavity_qed::store) that only this build reads.
    Ship(ShipArgs),
}

#[derive(Debug, Args)]
pub struct ShipArgs {
    /// The folder to write the tables into (created when missing)
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
}

/// The most g/g0 rows of `coefficients`: each is one steady-state solve (~0.1-0.4 ms).
pub const MAX_POINTS: usize = 100_000;

#[derive(Debug, Args)]
pub struct CoefficientsArgs {
    /// Photons in the empty cavity on resonance, n = (eps/kappa)^2 [default: 0.3]; several
    /// comma-separated levels only with --plot (the CSV is for one level)
    #[arg(long, value_name = "N[,N...]", value_parser = finite_list, allow_negative_numbers = true)]
    pub drive: Option<List>,
    /// Comma-separated g/g0 values in [0, 1] [default: 0.3,0.6,0.85,0.95]
    #[arg(long, value_name = "G[,G...]", value_parser = finite_list, conflicts_with = "points", allow_negative_numbers = true)]
    pub g: Option<List>,
    /// K evenly spaced g/g0 in [0, 1] instead of --g (2 <= K <= 100000)
    #[arg(long, value_name = "K")]
    pub points: Option<usize>,
    /// Also write the antinode maps U(rho) and T(rho) for every drive level as SVG
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub cavity: CavityArgs,
}

#[derive(Debug, Args)]
pub struct TrapArgs {
    /// Comma-separated drive levels [photons in the empty cavity on resonance] [default: 0.3]
    #[arg(long, value_name = "N[,N...]", value_parser = finite_list, allow_negative_numbers = true)]
    pub drive: Option<List>,
    #[command(flatten)]
    pub cavity: CavityArgs,
}

#[derive(Debug, Args)]
pub struct DetectionArgs {
    /// Drive [photons in the empty cavity on resonance], > 0
    #[arg(long, value_name = "N", default_value_t = 0.3, value_parser = finite, allow_negative_numbers = true)]
    pub drive: f64,
    /// Target position sensitivity [nm/sqrt(Hz)] (the paper's is 20)
    #[arg(long, value_name = "S", default_value_t = 20.0, value_parser = finite, allow_negative_numbers = true)]
    pub sensitivity_nm: f64,
    #[command(flatten)]
    pub cavity: CavityArgs,
}

#[derive(Debug, Args)]
pub struct TimingArgs {
    /// Drive [photons in the empty cavity on resonance]
    #[arg(long, value_name = "N", default_value_t = 0.3, value_parser = finite, allow_negative_numbers = true)]
    pub drive: f64,
    /// g/g0 of the timed steady state, in [0, 1]
    #[arg(long, value_name = "G", default_value_t = 0.9, value_parser = finite, allow_negative_numbers = true)]
    pub g: f64,
    /// Repetitions of the timed steady state (>= 1)
    #[arg(long, value_name = "K", default_value_t = 2000)]
    pub reps: usize,
    #[command(flatten)]
    pub cavity: CavityArgs,
}

/// The physical parameters, in the paper's units. Unset flags keep the library's
/// defaults exactly (no round trip through these units).
#[derive(Debug, Args)]
pub struct CavityArgs {
    /// Peak coupling g0/2pi [MHz] [default: 110]
    #[arg(long, value_name = "MHZ", value_parser = finite, allow_negative_numbers = true)]
    pub g0_mhz: Option<f64>,
    /// Cavity field decay rate kappa/2pi [MHz] [default: 14.2]
    #[arg(long, value_name = "MHZ", value_parser = finite, allow_negative_numbers = true)]
    pub kappa_mhz: Option<f64>,
    /// Atomic dipole decay rate gamma/2pi [MHz] [default: 2.6]
    #[arg(long, value_name = "MHZ", value_parser = finite, allow_negative_numbers = true)]
    pub gamma_mhz: Option<f64>,
    /// Cavity detuning (wc - wa)/2pi [MHz] [default: -47]
    #[arg(long, value_name = "MHZ", value_parser = finite, allow_negative_numbers = true)]
    pub cavity_detuning_mhz: Option<f64>,
    /// Probe detuning (wp - wa)/2pi [MHz] [default: -125]
    #[arg(long, value_name = "MHZ", value_parser = finite, allow_negative_numbers = true)]
    pub probe_detuning_mhz: Option<f64>,
    /// Wavelength [nm] [default: 852.35, the Cs D2 line]
    #[arg(long, value_name = "NM", value_parser = finite, allow_negative_numbers = true)]
    pub wavelength_nm: Option<f64>,
    /// Mode waist w0 [um] [default: 14]
    #[arg(long, value_name = "UM", value_parser = finite, allow_negative_numbers = true)]
    pub waist_um: Option<f64>,
    /// Atomic mass [u] [default: 132.905, 133Cs]
    #[arg(long, value_name = "AMU", value_parser = finite, allow_negative_numbers = true)]
    pub mass_amu: Option<f64>,
    /// Fixed Fock truncation N, checked by convergence [default: the smallest N that
    /// converges]
    #[arg(long, value_name = "N")]
    pub fock: Option<usize>,
    /// What every --drive counts: photons in the empty cavity on resonance, or at the
    /// probe frequency (n_probe = n kappa^2/(kappa^2 + dcp^2), 0.0321 n at the paper's
    /// parameters)
    #[arg(long, value_enum, value_name = "REFERENCE", default_value_t = DriveReference::Resonance)]
    pub drive_reference: DriveReference,
}

/// A cavity flag: the parameter's name in the library, the flag, the value as given, its
/// factor to SI units, and the field it sets.
type CavityFlag = (
    &'static str,
    &'static str,
    Option<f64>,
    f64,
    fn(&mut Parameters) -> &mut f64,
);

impl CavityArgs {
    fn flags(&self) -> [CavityFlag; 8] {
        [
            ("g0", "--g0-mhz", self.g0_mhz, TWO_PI_MHZ, |p| &mut p.g0),
            ("kappa", "--kappa-mhz", self.kappa_mhz, TWO_PI_MHZ, |p| {
                &mut p.kappa
            }),
            ("gamma", "--gamma-mhz", self.gamma_mhz, TWO_PI_MHZ, |p| {
                &mut p.gamma
            }),
            (
                "detuning_cavity",
                "--cavity-detuning-mhz",
                self.cavity_detuning_mhz,
                TWO_PI_MHZ,
                |p| &mut p.detuning_cavity,
            ),
            (
                "detuning_probe",
                "--probe-detuning-mhz",
                self.probe_detuning_mhz,
                TWO_PI_MHZ,
                |p| &mut p.detuning_probe,
            ),
            (
                "wavelength",
                "--wavelength-nm",
                self.wavelength_nm,
                1e-9,
                |p| &mut p.wavelength,
            ),
            ("waist", "--waist-um", self.waist_um, 1e-6, |p| &mut p.waist),
            ("mass", "--mass-amu", self.mass_amu, AMU_KG, |p| &mut p.mass),
        ]
    }

    /// The validated parameters.
    pub fn parameters(&self) -> Result<Parameters, Failure> {
        let mut p = Parameters::default();
        for (_, _, value, unit, field) in self.flags() {
            if let Some(v) = value {
                *field(&mut p) = v * unit;
            }
        }
        p.fock_states = self.fock;
        p.drive_reference = self.drive_reference;
        p.validate().map_err(|e| self.error(e))?;
        Ok(p)
    }

    /// A library error about a parameter, as the flag that sets it with the value as the
    /// user gave it.
    pub fn error(&self, e: ParameterError) -> Failure {
        if e.name == "fock_states" {
            return Failure::invalid("--fock", e.value, &e.allowed);
        }
        if e.name == "drive" {
            return Failure::invalid("--drive", shown(e.value), &e.allowed);
        }
        match self.flags().into_iter().find(|f| f.0 == e.name) {
            Some((_, flag, Some(v), ..)) => Failure::invalid(flag, shown(v), &e.allowed),
            Some((_, flag, None, unit, _)) => {
                Failure::invalid(flag, shown(e.value / unit), &e.allowed)
            }
            None => Failure::Usage(e.to_string()),
        }
    }
}

/// A drive level as given and its drive on resonance, n = (ε/κ)² \[photons\].
#[derive(Clone, Copy, Debug)]
pub struct Drive {
    pub level: f64,
    pub resonant: f64,
}

/// Drive levels, each checked and converted under `p`'s drive reference.
pub fn drives(list: &Option<List>, p: &Parameters) -> Result<Vec<Drive>, Failure> {
    let drives = list.as_ref().map_or(vec![0.3], |l| l.0.clone());
    drives.into_iter().map(|d| drive(d, false, p)).collect()
}

impl CoefficientsArgs {
    /// The g/g0 values of the rows.
    pub fn g_values(&self) -> Result<Vec<f64>, Failure> {
        let g = match self.points {
            Some(k) if !(2..=MAX_POINTS).contains(&k) => {
                return Err(Failure::invalid(
                    "--points",
                    k,
                    format!("2..={MAX_POINTS} (each point is one steady-state solve)"),
                ))
            }
            Some(k) => (0..k).map(|i| i as f64 / (k - 1) as f64).collect(),
            None => self
                .g
                .as_ref()
                .map_or(vec![0.3, 0.6, 0.85, 0.95], |l| l.0.clone()),
        };
        if g.len() > MAX_POINTS {
            return Err(Failure::flag(
                "--g",
                format!("more than {MAX_POINTS} values"),
            ));
        }
        if let Some(bad) = g.iter().find(|v| !(0.0..=1.0).contains(*v)) {
            return Err(Failure::flag(
                "--g",
                format!("{bad} is outside [0, 1] (values are g/g0)"),
            ));
        }
        Ok(g)
    }
}

/// A single drive level, checked and converted under `p`'s drive reference; `positive`:
/// zero is rejected too (nothing to detect).
pub fn drive(d: f64, positive: bool, p: &Parameters) -> Result<Drive, Failure> {
    let resonant = p
        .checked_resonant_drive(d)
        .map_err(|e| Failure::invalid("--drive", shown(d), e.allowed))?;
    if positive && d == 0.0 {
        return Err(Failure::invalid(
            "--drive",
            d,
            format!(
                "0 < drive <= {} photons (at 0 there is no signal to detect)",
                p.level_of(MAX_DRIVE)
            ),
        ));
    }
    Ok(Drive { level: d, resonant })
}
