//! The numbers of the report: the model's characteristic numbers, the ρ period
//! distribution, every set's statistics and the significance tests between sets.

use super::orbit::{Cycle, RadialPotential};
use super::plan::{Calibration, DataSet, Group, Paper, Reading, Role, PAPER_RHO_PERIOD};
use super::Reproduction;
use crate::drops::DropRow;
use crate::stats::{
    bootstrap_mean_difference, estimate, lifetime, mann_whitney, quantile, Interval, MannWhitney,
};
use cavity_qed::detection::{calibrate_efficiency, position_sensitivity};
use cavity_qed::{Trap, K_B};
use serde::Serialize;

/// The hysteresis of the turning-point detector on ρ(t) \[m\]: well above the wiggles
/// momentum diffusion puts on ρ within a µs, well below the amplitudes of trapped orbits.
pub const CYCLE_BAND: f64 = 100e-9;

/// The sample length of the controller \[s\].
pub const SAMPLE: f64 = 1e-6;

/// The four drive levels of the paper \[photons in the empty cavity, as it gives them\].
pub const LEVELS: [(&str, f64); 4] = [("exlo", 0.05), ("lo", 0.15), ("hi", 0.3), ("exhi", 0.6)];

/// The model's numbers that could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct AnalysisError(pub String);

/// The heating of a radial oscillation through the axis (`cavity_qed::trap::Heating`),
/// in µK × k_B per full oscillation.
#[derive(Clone, Debug, Serialize)]
pub struct HeatingNumbers {
    /// The oscillation's turning point \[m\].
    pub amplitude_m: f64,
    /// Its full period \[s\] (its ρ period is half of it).
    pub period_s: f64,
    pub dipole_uk: f64,
    pub recoil_uk: f64,
    pub friction_uk: f64,
    pub total_uk: f64,
    /// The total as a fraction of the well depth.
    pub fraction_of_depth: f64,
}

/// The trap at one drive level.
#[derive(Clone, Debug, Serialize)]
pub struct Level {
    pub name: &'static str,
    /// The level as the paper gives it, and the drive on resonance it is read as.
    pub drive: f64,
    pub resonant_drive: f64,
    pub depth_uk: f64,
    pub axial_mhz: f64,
    pub radial_khz: f64,
    pub rho_peak_over_w0: f64,
    pub transmission_peak: f64,
    /// The empty cavity's transmission at this drive \[photons\].
    pub transmission_empty: f64,
    pub heating: HeatingNumbers,
}

/// The model's characteristic numbers under one reading.
#[derive(Clone, Debug, Serialize)]
pub struct ModelNumbers {
    pub levels: Vec<Level>,
    /// Position sensitivity on the side of the mode at hi, at the reading's efficiency and
    /// at η = 1 \[m/√Hz\], where (ρ) and the efficiency the paper's 20 nm/√Hz needs.
    pub sensitivity: f64,
    pub sensitivity_ideal: f64,
    pub sensitivity_rho: f64,
    pub efficiency_for_paper: f64,
    /// The trigger threshold as a fraction of exlo's rise from the empty cavity to T(ρ)'s
    /// peak.
    pub threshold_fraction: f64,
}

impl ModelNumbers {
    /// The numbers under `reading`; the heating is taken at the median amplitude of the
    /// ρ cycles measured in `periods` (0.3 w0 when none was).
    pub fn compute(reading: Reading, periods: &Periods) -> Result<ModelNumbers, AnalysisError> {
        Self::computed(reading, periods).map_err(AnalysisError)
    }
    fn computed(reading: Reading, periods: &Periods) -> Result<ModelNumbers, String> {
        let p = reading.cavity();
        let calibration = reading.calibration();
        let amplitude = periods.median_amplitude().unwrap_or(0.3 * p.waist);
        let mut levels = Vec::new();
        for (name, drive) in LEVELS {
            let table = reading.table_at(drive)?;
            let t = Trap::at_antinode(&p, &table);
            let h = Trap::heating(&p, &table, amplitude);
            let uk = |e: f64| e / K_B * 1e6;
            levels.push(Level {
                name,
                drive,
                resonant_drive: table.drive(),
                depth_uk: uk(t.depth),
                axial_mhz: t.axial_frequency.unwrap_or(f64::NAN) / 1e6,
                radial_khz: t.radial_frequency.unwrap_or(f64::NAN) / 1e3,
                rho_peak_over_w0: t.rho_peak / p.waist,
                transmission_peak: t.transmission_peak,
                transmission_empty: table.drive() * p.probe_fraction(),
                heating: HeatingNumbers {
                    amplitude_m: h.amplitude,
                    period_s: h.period,
                    dipole_uk: uk(h.dipole),
                    recoil_uk: uk(h.recoil),
                    friction_uk: uk(h.friction),
                    total_uk: uk(h.total()),
                    fraction_of_depth: h.total() / t.depth,
                },
            });
        }
        let hi = reading.table_at(0.3)?;
        let c = calibrate_efficiency(&hi, &p, SAMPLE, 20e-9);
        let exlo = &levels[0];
        Ok(ModelNumbers {
            sensitivity: position_sensitivity(
                c.transmission,
                c.slope,
                p.kappa,
                calibration.detection_efficiency,
                SAMPLE,
            ),
            sensitivity_ideal: c.best_sensitivity,
            sensitivity_rho: c.rho,
            efficiency_for_paper: c.efficiency,
            threshold_fraction: (calibration.trigger_threshold - exlo.transmission_empty)
                / (exlo.transmission_peak - exlo.transmission_empty),
            levels,
        })
    }

    pub fn level(&self, name: &str) -> &Level {
        self.levels
            .iter()
            .find(|l| l.name == name)
            .expect("a paper level")
    }
}

/// The ρ cycles of one constant-drive set.
#[derive(Clone, Debug, Serialize)]
pub struct PeriodSet {
    pub id: &'static str,
    pub level: &'static str,
    /// The level as the paper gives it, and its drive on resonance under the reading.
    pub drive: f64,
    pub resonant_drive: f64,
    pub drops: u64,
    pub seed: u64,
    #[serde(skip)]
    pub cycles: Vec<Cycle>,
    /// The potential's period for each cycle's turning points (NaN where they are not
    /// those of a bound orbit).
    #[serde(skip)]
    pub predicted: Vec<f64>,
    pub n: usize,
    pub period_quartiles_s: [f64; 3],
    pub amplitude_quartiles_m: [f64; 3],
    /// Measured / predicted period, quartiles, over the cycles with a prediction.
    pub ratio_quartiles: [f64; 3],
    pub n_predicted: usize,
}

/// The ρ period distribution of the trapped atoms of the constant-drive 2D sets.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Periods {
    pub sets: Vec<PeriodSet>,
}

fn quartiles(v: &[f64]) -> [f64; 3] {
    [quantile(v, 0.25), quantile(v, 0.5), quantile(v, 0.75)]
}

/// The level a constant-drive 2D set holds after its trigger.
fn constant_level(set: &DataSet) -> (&'static str, f64) {
    match set.system {
        "ConstantExhi2D" => ("exhi", 0.6),
        _ => ("hi", 0.3),
    }
}

impl Periods {
    /// Adds the cycles of `set`'s first `drops` drops.
    pub fn add(&mut self, reading: Reading, set: &DataSet, drops: u64, cycles: Vec<Cycle>) {
        let (level, drive) = constant_level(set);
        let p = reading.cavity();
        let table = reading.table(drive).ok();
        let predicted: Vec<f64> = match &table {
            Some(table) => {
                let u = RadialPotential::new(&p, table);
                cycles
                    .iter()
                    .map(|c| u.period(c.rho_min, c.rho_max).unwrap_or(f64::NAN))
                    .collect()
            }
            None => vec![f64::NAN; cycles.len()],
        };
        let periods: Vec<f64> = cycles.iter().map(|c| c.period).collect();
        let amplitudes: Vec<f64> = cycles.iter().map(Cycle::amplitude).collect();
        let ratios: Vec<f64> = cycles
            .iter()
            .zip(&predicted)
            .filter(|(_, p)| p.is_finite())
            .map(|(c, p)| c.period / p)
            .collect();
        self.sets.push(PeriodSet {
            id: set.id,
            level,
            drive,
            resonant_drive: table.map_or(f64::NAN, |t| t.drive()),
            drops,
            seed: set.seed,
            n: cycles.len(),
            period_quartiles_s: quartiles(&periods),
            amplitude_quartiles_m: quartiles(&amplitudes),
            ratio_quartiles: quartiles(&ratios),
            n_predicted: ratios.len(),
            cycles,
            predicted,
        });
    }

    /// The median amplitude of all cycles \[m\], if any was measured.
    pub fn median_amplitude(&self) -> Option<f64> {
        let all: Vec<f64> = self
            .sets
            .iter()
            .flat_map(|s| s.cycles.iter().map(Cycle::amplitude))
            .collect();
        (!all.is_empty()).then(|| quantile(&all, 0.5))
    }

    /// The median period of all cycles \[s\].
    pub fn median(&self) -> f64 {
        let all: Vec<f64> = self
            .sets
            .iter()
            .flat_map(|s| s.cycles.iter().map(|c| c.period))
            .collect();
        quantile(&all, 0.5)
    }

    /// s = (the median ρ period) / (the paper's 50 µs), to two decimals (the study's
    /// timings are then round numbers of ns); 1 when no cycle was measured.
    pub fn timescale_factor(&self) -> f64 {
        let m = self.median();
        if m.is_finite() {
            (m / PAPER_RHO_PERIOD * 100.0).round() / 100.0
        } else {
            1.0
        }
    }
}

/// Mean ± standard error and n (JSON null when undefined).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Stat {
    pub mean: Option<f64>,
    pub se: Option<f64>,
    pub n: usize,
}

impl Stat {
    fn of(v: &[f64]) -> Stat {
        let e = estimate(v);
        let f = |x: f64| x.is_finite().then_some(x);
        Stat {
            mean: f(e.mean),
            se: f(e.standard_error),
            n: e.n,
        }
    }
}

/// A set's lifetime with its 95 % interval and its number of losses.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Life {
    pub tau: Option<f64>,
    pub lo: Option<f64>,
    pub hi: Option<f64>,
    pub losses: usize,
}

/// One set's statistics.
#[derive(Clone, Debug, Serialize)]
pub struct SetStats {
    pub id: &'static str,
    pub label: String,
    pub system: &'static str,
    pub overrides: Vec<String>,
    pub group: Group,
    pub role: Role,
    pub paper: Paper,
    pub drops: u64,
    pub seed: u64,
    pub triggers: usize,
    pub dwell_ge_615us: usize,
    pub dwell_s: Stat,
    pub lifetime: Life,
    pub m: Stat,
    pub m_prime: Stat,
    /// (E_late − E_early)/k_B per atom \[K\], E_late over the late window of M (3D) or
    /// M′ (2D).
    pub energy_change: Stat,
    /// E_early/k_B of the same atoms \[K\].
    pub energy_early: Stat,
    /// mean ΔE / mean |E_early|, with the standard error of the numerator's mean.
    pub energy_fraction: Stat,
    /// The two-sided p of mean ΔE = 0 (normal approximation).
    pub energy_p: Option<f64>,
    pub switches_per_ms: Stat,
    pub wall_s: f64,
}

/// A test between two groups of sets on one quantity.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub a: Vec<&'static str>,
    pub b: Vec<&'static str>,
    /// `m`, `m_prime`, `energy_change` or `dwell`.
    pub quantity: &'static str,
    pub n_a: usize,
    pub n_b: usize,
    pub mann_whitney: Option<MannWhitney>,
    /// mean(a) − mean(b) with its 95 % bootstrap interval.
    pub bootstrap: Option<Interval>,
}

/// Lifetime a against lifetime b: the ratio and the p of equal rates (log-normal
/// approximation of the two maximum-likelihood estimates).
#[derive(Clone, Debug, Serialize)]
pub struct LifetimeRatio {
    pub a: &'static str,
    pub b: &'static str,
    pub ratio: Option<f64>,
    pub p: Option<f64>,
}

/// Everything `results.json` holds.
#[derive(Debug, Serialize)]
pub struct Results {
    pub reading: Reading,
    /// What a level counts under the reading, in words.
    pub counts: &'static str,
    pub calibration: Calibration,
    /// The drops' kinetic energy on arrival at the axis from the calibration's MOT height,
    /// m g (H − y_start) / k_B \[µK\].
    pub arrival_kinetic_uk: f64,
    /// The overrides every set of the reading carries.
    pub reading_overrides: Vec<String>,
    pub command: String,
    pub revision: String,
    pub version: &'static str,
    pub jobs: usize,
    pub fraction: f64,
    pub wall_s: f64,
    pub scale: f64,
    pub median_rho_period_s: f64,
    pub model: ModelNumbers,
    pub periods: Periods,
    pub sets: Vec<SetStats>,
    pub comparisons: Vec<Comparison>,
    pub lifetimes: Vec<LifetimeRatio>,
}

/// Bootstrap resamples of each comparison.
pub const RESAMPLES: usize = 10_000;

fn triggered(rows: &[DropRow]) -> impl Iterator<Item = &DropRow> {
    rows.iter().filter(|r| r.trigger_time.is_some())
}

/// The late energy of a set's figure of merit: M's window in 3D, M′'s in 2D.
fn late_energy(group: Group, r: &DropRow) -> Option<f64> {
    match group {
        Group::TwoD | Group::Scaled2D => r.energy_late_prime,
        _ => r.energy_late,
    }
}

/// Per-atom values of `quantity` over the triggered drops.
pub fn values(quantity: &str, group: Group, rows: &[DropRow]) -> Vec<f64> {
    triggered(rows)
        .filter_map(|r| match quantity {
            "m" => r.m,
            "m_prime" => r.m_prime,
            "dwell" => r.dwell_time,
            "energy_change" => Some((late_energy(group, r)? - r.energy_early?) / K_B),
            "energy_early" => Some(r.energy_early? / K_B),
            other => unreachable!("no quantity {other}"),
        })
        .collect()
}

fn set_stats(r: &super::SetResult) -> SetStats {
    let s = &r.set;
    let rows = &r.rows;
    let dwells: Vec<(f64, bool)> = triggered(rows)
        .filter_map(|x| x.dwell_time.map(|d| (d, x.escape_reason == "stop_time")))
        .collect();
    let life = lifetime(&dwells);
    let losses = dwells.iter().filter(|d| !d.1).count();
    let finite = |x: f64| x.is_finite().then_some(x);
    let k = 1.96 / (losses as f64).sqrt();
    let energy = values("energy_change", s.group, rows);
    let e = estimate(&energy);
    let early: Vec<f64> = triggered(rows)
        .filter(|x| late_energy(s.group, x).is_some())
        .filter_map(|x| Some(x.energy_early? / K_B))
        .collect();
    let e0 = estimate(&early);
    let fraction = Stat {
        mean: finite(e.mean / e0.mean.abs()),
        se: finite(e.standard_error / e0.mean.abs()),
        n: e.n,
    };
    let switches: Vec<f64> = triggered(rows)
        .filter_map(|x| Some(x.switches? as f64 / (x.dwell_time? * 1e3)))
        .filter(|v| v.is_finite())
        .collect();
    SetStats {
        id: s.id,
        label: s.label.clone(),
        system: s.system,
        overrides: s.overrides.clone(),
        group: s.group,
        role: s.role,
        paper: s.paper,
        drops: s.drops,
        seed: s.seed,
        triggers: r.summary.triggers,
        dwell_ge_615us: r.summary.dwell_ge_615us,
        dwell_s: Stat::of(&dwells.iter().map(|d| d.0).collect::<Vec<_>>()),
        lifetime: Life {
            tau: finite(life.mean),
            lo: finite(life.mean * (-k).exp()),
            hi: finite(life.mean * k.exp()),
            losses,
        },
        m: Stat::of(&values("m", s.group, rows)),
        m_prime: Stat::of(&values("m_prime", s.group, rows)),
        energy_change: Stat::of(&energy),
        energy_early: Stat::of(&early),
        energy_fraction: fraction,
        energy_p: finite(libm::erfc(
            (e.mean / e.standard_error).abs() / std::f64::consts::SQRT_2,
        )),
        switches_per_ms: Stat::of(&switches),
        wall_s: r.wall,
    }
}

impl Results {
    pub fn of(r: &Reproduction) -> Results {
        let sets: Vec<SetStats> = r.sets.iter().map(set_stats).collect();
        let rows_of = |ids: &[&'static str], quantity: &str| -> Vec<f64> {
            r.sets
                .iter()
                .filter(|s| ids.contains(&s.set.id))
                .flat_map(|s| values(quantity, s.set.group, &s.rows))
                .collect()
        };
        let mut comparisons = Vec::new();
        let mut compare = |a: &[&'static str], b: &[&'static str], quantity: &'static str| {
            let (va, vb) = (rows_of(a, quantity), rows_of(b, quantity));
            let seed = 1000 + comparisons.len() as u64;
            comparisons.push(Comparison {
                a: a.to_vec(),
                b: b.to_vec(),
                quantity,
                n_a: va.len(),
                n_b: vb.len(),
                mann_whitney: mann_whitney(&va, &vb),
                bootstrap: bootstrap_mean_difference(&va, &vb, RESAMPLES, seed),
            });
        };
        // Table I: each closed-loop set against each open-loop set of its size, and the
        // pooled sets against each other; then the strategies beyond the paper.
        for (a, b) in [
            (&["C1"][..], &["O1"][..]),
            (&["C1"], &["O3"]),
            (&["C2"], &["O2"]),
            (&["C2"], &["O4"]),
            (&["C1", "C2"], &["O1", "O2"]),
            (&["C1", "C2"], &["O3", "O4"]),
            (&["N3"], &["O1", "O2", "O3", "O4"]),
            (&["P3"], &["O1", "O2", "O3", "O4"]),
            (&["P3"], &["C1", "C2"]),
            (&["M3"], &["O1", "O2", "O3", "O4"]),
            (&["M3"], &["C1", "C2"]),
        ] {
            compare(a, b, "m");
        }
        for quantity in ["m_prime", "energy_change"] {
            for b in ["E2", "H2", "L2"] {
                compare(&["W2"], &[b], quantity);
            }
            for a in ["N2", "P2", "M2"] {
                compare(&[a], &["E2"], quantity);
            }
            compare(&["M2"], &["W2"], quantity);
        }
        for (a, b) in [("C1s", "O1s"), ("C1s", "O3s")] {
            compare(&[a], &[b], "m");
        }
        for quantity in ["m_prime", "energy_change"] {
            compare(&["W2s"], &["L2s"], quantity);
            compare(&["W2s"], &["W2"], quantity);
        }
        let life = |id: &str| sets.iter().find(|s| s.id == id).map(|s| s.lifetime);
        let mut lifetimes = Vec::new();
        for (a, b) in [
            ("W2", "E2"),
            ("W2", "H2"),
            ("W2", "L2"),
            ("E2", "H2"),
            ("H2", "L2"),
            ("N2", "E2"),
            ("P2", "E2"),
            ("M2", "E2"),
            ("M2", "W2"),
            ("M2", "P2"),
            ("C1", "O1"),
            ("C2", "O2"),
            ("W2s", "W2"),
            ("W2s", "L2s"),
            ("C1s", "C1"),
        ] {
            let (Some(x), Some(y)) = (life(a), life(b)) else {
                continue;
            };
            let ratio = x.tau.zip(y.tau).map(|(p, q)| p / q);
            let p = ratio.and_then(|q| {
                let se = (1.0 / x.losses as f64 + 1.0 / y.losses as f64).sqrt();
                let z = q.ln() / se;
                z.is_finite()
                    .then(|| libm::erfc(z.abs() / std::f64::consts::SQRT_2))
            });
            lifetimes.push(LifetimeRatio {
                a: life_id(&sets, a),
                b: life_id(&sets, b),
                ratio,
                p,
            });
        }
        Results {
            reading: r.reading,
            counts: r.reading.counts(),
            calibration: r.reading.calibration(),
            arrival_kinetic_uk: {
                let (p, c) = (r.reading.cavity(), r.reading.calibration());
                let start = cavity_qed::DropDistribution::default().start_height;
                p.mass * 9.81 * (c.mot_height - start) / K_B * 1e6
            },
            reading_overrides: r.reading.overrides(),
            command: r.options.command.clone(),
            revision: r.options.revision.clone(),
            version: env!("CARGO_PKG_VERSION"),
            jobs: r.options.jobs,
            fraction: r.options.fraction,
            wall_s: r.wall,
            scale: r.plan.scale,
            median_rho_period_s: r.periods.median(),
            model: r.model.clone(),
            periods: r.periods.clone(),
            sets,
            comparisons,
            lifetimes,
        }
    }

    pub fn set(&self, id: &str) -> &SetStats {
        self.sets
            .iter()
            .find(|s| s.id == id)
            .expect("a planned set")
    }

    /// The comparison of `a` against `b` on `quantity`.
    pub fn comparison(&self, a: &[&str], b: &[&str], quantity: &str) -> Option<&Comparison> {
        self.comparisons
            .iter()
            .find(|c| c.a == a && c.b == b && c.quantity == quantity)
    }

    pub fn lifetime_ratio(&self, a: &str, b: &str) -> Option<&LifetimeRatio> {
        self.lifetimes.iter().find(|l| l.a == a && l.b == b)
    }
}

fn life_id(sets: &[SetStats], id: &str) -> &'static str {
    sets.iter().find(|s| s.id == id).map_or("", |s| s.id)
}
