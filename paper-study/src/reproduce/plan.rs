//! The data sets of the reproduction: the paper's (Table I; section IV.E), the
//! strategies beyond them, and the timescale study.
//!
//! Every set has its own range of seeds, so no two sets share an atom drop and the sets
//! are independent samples, as the significance tests assume (the paper's sets were
//! independent too: C1 and O1 have different numbers of triggers).
//!
//! The whole plan runs once per [`Reading`] of the paper's drive levels, on the same
//! seeds: a set and its twin under the other reading see the same drops.

use cavity_qed::params::DriveReference;
use cavity_qed::{CoefficientTable, Parameters, PlantParameters};

/// A coefficient table that could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct PlanError(pub String);

/// What the paper's drive levels (0.05 / 0.15 / 0.3 / 0.6 "photons in the empty cavity")
/// count; the reproduction runs every set under each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reading {
    /// Photons in the empty cavity driven on resonance (Fig. 2's caption).
    Resonance,
    /// Photons in the empty cavity driven at the probe frequency, Δcp = 2π × 78 MHz away
    /// (n on resonance = 31.2 × the level at the paper's parameters).
    Probe,
}

/// The free parameters a reading is calibrated with (docs/physics.md, "Calibration status"),
/// set explicitly on every one of its sets.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Calibration {
    /// The controller's trigger threshold \[photons\]: the same fraction (0.57) of the
    /// exlo rise from the empty cavity to T(ρ)'s peak under either reading.
    pub trigger_threshold: f64,
    /// The drop aperture \[m\]: about 27 % of the 3D drops trigger, as in Table I.
    pub drop_aperture: f64,
    /// MOT height \[m\] and temperature \[K\]: the energy budget (the arrival kinetic
    /// energy below the hi well depth), the same drops under both readings.
    pub mot_height: f64,
    pub temperature: f64,
    /// The detection efficiency η: where the exlo trigger is reliable (the paper's
    /// 20 nm/√Hz is not, under either reading).
    pub detection_efficiency: f64,
}

impl Reading {
    /// Both readings, in the report's order.
    pub const ALL: [Reading; 2] = [Reading::Resonance, Reading::Probe];

    /// The reading whose levels count as `reference` says.
    pub fn of(reference: DriveReference) -> Reading {
        match reference {
            DriveReference::Resonance => Reading::Resonance,
            DriveReference::Probe => Reading::Probe,
        }
    }

    /// The reading's name: its folder, and the FMUs' `drive_reference` item.
    pub fn name(self) -> &'static str {
        self.reference().name()
    }

    /// What a level counts, in words.
    pub fn counts(self) -> &'static str {
        match self {
            Reading::Resonance => "photons in the empty cavity on resonance",
            Reading::Probe => "photons in the empty cavity at the probe frequency",
        }
    }

    pub fn reference(self) -> DriveReference {
        match self {
            Reading::Resonance => DriveReference::Resonance,
            Reading::Probe => DriveReference::Probe,
        }
    }

    /// The default cavity with this reading's drive reference.
    pub fn cavity(self) -> Parameters {
        Parameters {
            drive_reference: self.reference(),
            ..Parameters::default()
        }
    }

    /// The coefficient table of a level as the paper gives it, read this way.
    pub fn table(self, level: f64) -> Result<CoefficientTable, PlanError> {
        self.table_at(level).map_err(PlanError)
    }
    pub(crate) fn table_at(self, level: f64) -> Result<CoefficientTable, String> {
        let p = self.cavity();
        let n = p.checked_resonant_drive(level).map_err(|e| e.to_string())?;
        CoefficientTable::new(&p, n).map_err(|e| e.to_string())
    }

    /// The calibration of the free parameters under this reading (each measured; the
    /// docs/physics.md's "Calibration status" gives the commands).
    pub fn calibration(self) -> Calibration {
        // The resonance reading's calibration is the FMUs' defaults.
        let (plant, controller) = (PlantParameters::default(), feedback::Params::default());
        let drop = plant.drop.unwrap_or_default();
        let drops = Calibration {
            trigger_threshold: controller.trigger_threshold,
            drop_aperture: drop.aperture,
            mot_height: drop.mot_height,
            temperature: drop.temperature,
            detection_efficiency: plant.detection_efficiency,
        };
        match self {
            Reading::Resonance => drops,
            Reading::Probe => Calibration {
                trigger_threshold: 0.2,
                drop_aperture: PROBE_APERTURE,
                ..drops
            },
        }
    }

    /// The overrides every set of this reading starts with: the reference on both FMUs
    /// and the calibration, so that a set does not depend on the examples' defaults.
    pub fn overrides(self) -> Vec<String> {
        let c = self.calibration();
        let r = cosim_system::real;
        let item = format!("DriveReference.{}", self.name());
        vec![
            format!("plant.drive_reference={item}"),
            format!("controller.drive_reference={item}"),
            format!("controller.trigger_threshold={}", r(c.trigger_threshold)),
            format!("plant.drop_aperture={}", r(c.drop_aperture)),
            format!("plant.drop_mot_height={}", r(c.mot_height)),
            format!("plant.drop_temperature={}", r(c.temperature)),
            format!("plant.detection_efficiency={}", r(c.detection_efficiency)),
            format!(
                "controller.detection_efficiency={}",
                r(c.detection_efficiency)
            ),
        ]
    }
}

/// The drop aperture of the probe reading \[m\] (calibrated for Table I's 27 % of
/// triggers; see [`Reading::calibration`]).
pub const PROBE_APERTURE: f64 = 75e-6;

/// What the paper reports for a set.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum Paper {
    /// Table I: drops and trapped atoms; C2 also gives its dwells ≥ 615 µs.
    TableI {
        drops: u64,
        trapped: u64,
        dwell_ge_615us: Option<u64>,
    },
    /// Section IV.E: an exponential lifetime \[s\].
    Lifetime(f64),
    /// Nothing: a set beyond the paper's.
    None,
}

/// Which part of the report a set belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Group {
    /// 3D, Table I.
    TableI,
    /// 3D, strategies the paper describes but has no data set of.
    Beyond3D,
    /// 2D (section IV.E), the paper's four and the strategies beyond them.
    TwoD,
    /// The timescale study: 3D and 2D sets with the controller timings scaled by s.
    Scaled3D,
    Scaled2D,
}

/// Whether a set's strategy is closed loop, open loop, constant, or beyond the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Role {
    Closed,
    Open,
    Constant,
    Naive,
    PerfectSensing,
    /// The model-based estimator (beyond the paper; its section IV.D asks for one).
    ModelBased,
}

/// One data set: an example system under a reading, its own overrides, its drops and
/// first seed.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DataSet {
    pub id: &'static str,
    pub label: String,
    pub system: &'static str,
    /// The reading whose calibration the set runs with ([`Reading::overrides`]).
    pub reading: Reading,
    /// The set's own overrides, applied after its reading's.
    pub overrides: Vec<String>,
    pub drops: u64,
    pub seed: u64,
    pub group: Group,
    pub role: Role,
    pub paper: Paper,
}

/// All the data sets of one reading, with the timescale factor they were planned for.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Plan {
    pub reading: Reading,
    pub fraction: f64,
    pub scale: f64,
    pub sets: Vec<DataSet>,
}

/// Drops of each 2D set (the paper does not give them; its Fig. 10 histograms suggest
/// sets of the size of C1).
pub const TWO_D_DROPS: u64 = 2000;

/// Drops of each constant-drive 2D set whose ρ cycles are measured.
pub const PERIOD_DROPS: u64 = 500;

/// The paper's stated ρ period that its controller timings were tuned to \[s\].
pub const PAPER_RHO_PERIOD: f64 = 50e-6;

/// `n` scaled by the fraction, at least 20 drops (a set must trigger a few atoms).
fn scaled(n: u64, fraction: f64) -> u64 {
    ((n as f64 * fraction).round() as u64).max(20)
}

/// The drops whose ρ cycles are measured, at `fraction` of the reproduction.
pub fn period_drops(fraction: f64) -> u64 {
    scaled(PERIOD_DROPS, fraction)
}

/// A controller timing `t` \[s\] scaled by `s`, to whole 1 µs samples (the controller's
/// windows and filters are whole numbers of samples) \[s\].
pub fn scaled_time(t: f64, s: f64) -> f64 {
    (t * s * 1e6).round() / 1e6
}

/// The paper's controller timings scaled by `s` (times × s, the hysteresis limits × 1/s,
/// as ρ̇ at the same amplitude scales with 1/s), for a set whose open-loop period is
/// `open_loop_period` \[s\] (if it has one).
pub fn timescale_overrides(s: f64, open_loop_period: Option<f64>) -> Vec<String> {
    let r = cosim_system::real;
    let t = |name: &str, base: f64| format!("controller.{name}={}", r(scaled_time(base, s)));
    let mut v = vec![
        t("initial_switch_delay", 45e-6),
        t("wait_offset", 20e-6),
        t("slope_window", 40e-6),
        t("box_filter", 10e-6),
        format!("controller.lim={}", r(0.05 / s)),
        format!("controller.delta={}", r(0.03 / s)),
    ];
    if let Some(p) = open_loop_period {
        v.push(t("open_loop_period", p));
    }
    v
}

impl DataSet {
    /// Every override the set runs with: its reading's, then its own.
    pub fn applied(&self) -> Vec<String> {
        let mut all = self.reading.overrides();
        all.extend(self.overrides.iter().cloned());
        all
    }
}

impl Plan {
    /// The reproduction's sets under `reading` at `fraction` of the paper's sizes, the
    /// timescale study planned for the factor `scale`.
    pub fn paper(reading: Reading, fraction: f64, scale: f64) -> Plan {
        let n = |k| scaled(k, fraction);
        let table = |drops, trapped, dwell| Paper::TableI {
            drops,
            trapped,
            dwell_ge_615us: dwell,
        };
        let strategy = |s: &str| vec![format!("controller.strategy=Strategy.{s}")];
        let set =
            |id, label: &str, system, overrides: Vec<String>, drops, seed, group, role, paper| {
                DataSet {
                    id,
                    label: label.to_string(),
                    system,
                    reading,
                    overrides,
                    drops,
                    seed,
                    group,
                    role,
                    paper,
                }
            };
        use Group::*;
        use Role::*;
        let mut sets = vec![
            set(
                "C1",
                "closed loop (wait a cycle)",
                "WaitCycle3D",
                vec![],
                n(2000),
                1,
                TableI,
                Closed,
                table(2000, 534, None),
            ),
            set(
                "C2",
                "closed loop (wait a cycle)",
                "WaitCycle3D",
                vec![],
                n(5000),
                100_001,
                TableI,
                Closed,
                table(5000, 1335, Some(147)),
            ),
            set(
                "O1",
                "open loop, 45 µs",
                "OpenLoop45us3D",
                vec![],
                n(2000),
                200_001,
                TableI,
                Open,
                table(2000, 561, None),
            ),
            set(
                "O2",
                "open loop, 45 µs",
                "OpenLoop45us3D",
                vec![],
                n(5000),
                300_001,
                TableI,
                Open,
                table(5000, 1319, None),
            ),
            set(
                "O3",
                "open loop, 35 µs",
                "OpenLoop35us3D",
                vec![],
                n(2000),
                400_001,
                TableI,
                Open,
                table(2000, 552, None),
            ),
            set(
                "O4",
                "open loop, 35 µs",
                "OpenLoop35us3D",
                vec![],
                n(5000),
                500_001,
                TableI,
                Open,
                table(5000, 1322, None),
            ),
            set(
                "N3",
                "naive (switch at each crossing)",
                "Naive3D",
                vec![],
                n(2000),
                600_001,
                Beyond3D,
                Naive,
                Paper::None,
            ),
            set(
                "P3",
                "perfect sensing (true ρ̇)",
                "PerfectSensing3D",
                vec![],
                n(2000),
                700_001,
                Beyond3D,
                PerfectSensing,
                Paper::None,
            ),
            set(
                "M3",
                "model-based estimator (hi/lo)",
                "ModelBased3D",
                vec![],
                n(2000),
                800_001,
                Beyond3D,
                ModelBased,
                Paper::None,
            ),
            set(
                "W2",
                "closed loop (wait a cycle), exhi/hi",
                "WaitCycle2D",
                vec![],
                n(TWO_D_DROPS),
                1_000_001,
                TwoD,
                Closed,
                Paper::Lifetime(8.9e-3),
            ),
            set(
                "E2",
                "constant exhi",
                "ConstantExhi2D",
                vec![],
                n(TWO_D_DROPS),
                1_100_001,
                TwoD,
                Constant,
                Paper::Lifetime(2.6e-3),
            ),
            set(
                "H2",
                "constant hi",
                "ConstantHi2D",
                vec![],
                n(TWO_D_DROPS),
                1_200_001,
                TwoD,
                Constant,
                Paper::Lifetime(1.9e-3),
            ),
            set(
                "L2",
                "open loop, 40 µs, exhi/hi",
                "OpenLoop40us2D",
                vec![],
                n(TWO_D_DROPS),
                1_300_001,
                TwoD,
                Open,
                Paper::Lifetime(1.1e-3),
            ),
            set(
                "N2",
                "naive, exhi/hi",
                "WaitCycle2D",
                strategy("naive"),
                n(TWO_D_DROPS),
                1_400_001,
                TwoD,
                Naive,
                Paper::None,
            ),
            set(
                "P2",
                "perfect sensing, exhi/hi",
                "WaitCycle2D",
                strategy("perfect_sensing"),
                n(TWO_D_DROPS),
                1_500_001,
                TwoD,
                PerfectSensing,
                Paper::None,
            ),
            set(
                "M2",
                "model-based estimator, exhi/hi",
                "ModelBased2D",
                vec![],
                n(TWO_D_DROPS),
                1_600_001,
                TwoD,
                ModelBased,
                Paper::None,
            ),
        ];
        // The timescale study: the same seeds as the unscaled sets it is compared with,
        // so that a difference is the timings' alone (paired, not independent).
        let scaled_set = |base: &DataSet, id, group, period: Option<f64>| {
            let mut s = base.clone();
            s.id = id;
            s.label = format!("{}, timings × s", base.label);
            s.overrides.extend(timescale_overrides(scale, period));
            s.group = group;
            s.paper = Paper::None;
            s
        };
        let by_id = |id: &str, sets: &[DataSet]| {
            sets.iter()
                .find(|s| s.id == id)
                .cloned()
                .expect("a planned set")
        };
        let study = [
            ("C1", "C1s", Scaled3D, None),
            ("O1", "O1s", Scaled3D, Some(45e-6)),
            ("O3", "O3s", Scaled3D, Some(35e-6)),
            ("W2", "W2s", Scaled2D, None),
            ("L2", "L2s", Scaled2D, Some(40e-6)),
            ("N2", "N2s", Scaled2D, None),
        ];
        for (base, id, group, period) in study {
            let b = by_id(base, &sets);
            sets.push(scaled_set(&b, id, group, period));
        }
        Plan {
            reading,
            fraction,
            scale,
            sets,
        }
    }

    /// The constant-drive 2D sets whose ρ cycles give the period distribution.
    pub fn period_sets(&self) -> impl Iterator<Item = &DataSet> {
        self.sets
            .iter()
            .filter(|s| s.group == Group::TwoD && s.role == Role::Constant)
    }

    pub fn get(&self, id: &str) -> Option<&DataSet> {
        self.sets.iter().find(|s| s.id == id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_have_disjoint_seeds_except_the_paired_study() {
        let plan = Plan::paper(Reading::Resonance, 1.0, 2.34);
        let unscaled: Vec<&DataSet> = plan
            .sets
            .iter()
            .filter(|s| !matches!(s.group, Group::Scaled2D | Group::Scaled3D))
            .collect();
        for a in &unscaled {
            for b in &unscaled {
                if a.id != b.id {
                    let (a0, a1) = (a.seed, a.seed + a.drops);
                    assert!(
                        b.seed >= a1 || b.seed + b.drops <= a0,
                        "{} and {}",
                        a.id,
                        b.id
                    );
                }
            }
        }
        assert_eq!(plan.get("C2").unwrap().drops, 5000);
        let o1s = plan.get("O1s").unwrap();
        assert_eq!(o1s.seed, plan.get("O1").unwrap().seed);
        assert!(
            o1s.overrides
                .contains(&"controller.open_loop_period=1.05e-4".to_string()),
            "{:?}",
            o1s.overrides
        );
        assert!(o1s
            .overrides
            .contains(&"controller.lim=0.02136752136752137".to_string()));
        let quick = Plan::paper(Reading::Resonance, 0.01, 1.0);
        assert_eq!(quick.get("C1").unwrap().drops, 20);
        assert_eq!(quick.get("C2").unwrap().drops, 50);
    }

    #[test]
    fn every_set_of_a_reading_carries_its_reference_and_calibration() {
        for reading in Reading::ALL {
            let plan = Plan::paper(reading, 1.0, 1.0);
            let item = format!("DriveReference.{}", reading.name());
            for s in &plan.sets {
                let applied = s.applied();
                assert_eq!(applied[..8], reading.overrides()[..], "{}", s.id);
                assert_eq!(applied[8..], s.overrides[..], "{}", s.id);
                assert!(applied[0] == format!("plant.drive_reference={item}"));
                assert!(applied[1] == format!("controller.drive_reference={item}"));
            }
        }
        // The paired sets: the same seeds under both readings.
        let (a, b) = (
            Plan::paper(Reading::Resonance, 1.0, 2.0),
            Plan::paper(Reading::Probe, 1.0, 1.0),
        );
        for (x, y) in a.sets.iter().zip(&b.sets) {
            assert_eq!((x.id, x.seed, x.drops), (y.id, y.seed, y.drops));
        }
        assert_eq!(Reading::Probe.calibration().trigger_threshold, 0.2);
    }
}
