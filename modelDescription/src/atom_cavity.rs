//! The table of `AtomCavity.fmu`: the atom-cavity plant of `cavity_qed::Plant`.
//!
//! One communication step is one information sample (1 µs in the paper); inside it the
//! plant takes `substeps` dynamical steps and reports the detected transmission for that
//! interval. Start values are the paper's (and the model's calibrated defaults), taken
//! from `cavity_qed` so that the two cannot disagree.

use crate::cavity::{cavity_parameters, cavity_units, CavityVars};
use crate::types::*;
use cavity_qed::{DropDistribution, PlantParameters};

crate::var_enum! {
    /// Variables of the AtomCavity plant; the discriminant is the value reference.
    pub enum Var {
        Time = 0,
        G0 = 1,
        Kappa = 2,
        Gamma = 3,
        DetuningCavity = 4,
        DetuningProbe = 5,
        Wavelength = 6,
        Waist = 7,
        Mass = 8,
        Motion = 9,
        Seed = 10,
        Substeps = 11,
        ShotNoise = 12,
        DetectionEfficiency = 13,
        Drop = 14,
        X0 = 15,
        Y0 = 16,
        Z0 = 17,
        Vx0 = 18,
        Vy0 = 19,
        Vz0 = 20,
        DropMotHeight = 21,
        DropTemperature = 22,
        DropStartHeight = 23,
        DropAperture = 24,
        EscapeRadius = 25,
        CavityLength = 26,
        Gravity = 27,
        TableIntervals = 28,
        Dissipation = 29,
        Drive = 30,
        Transmission = 40,
        TransmissionIdeal = 41,
        X = 42,
        Y = 43,
        Z = 44,
        Rho = 45,
        RhoDot = 46,
        Vx = 47,
        Vy = 48,
        Vz = 49,
        Coupling = 50,
        Excited = 51,
        ForceX = 52,
        ForceY = 53,
        ForceZ = 54,
        KineticEnergy = 55,
        PotentialEnergy = 56,
        Escaped = 57,
        FockStates = 60,
    }
}

/// The shared cavity parameters' variants.
pub const CAVITY: CavityVars<Var> = CavityVars {
    g0: Var::G0,
    kappa: Var::Kappa,
    gamma: Var::Gamma,
    detuning_cavity: Var::DetuningCavity,
    detuning_probe: Var::DetuningProbe,
    wavelength: Var::Wavelength,
    waist: Var::Waist,
};

/// `Motion` item values.
pub const MOTION_FROZEN: i32 = 1;
/// `Motion` item values.
pub const MOTION_TWO_D: i32 = 2;
/// `Motion` item values.
pub const MOTION_THREE_D: i32 = 3;

/// The AtomCavity table.
pub fn model_description() -> ModelDescription {
    let p = PlantParameters::default();
    let d = DropDistribution::default();
    let mut md = ModelDescription::new(
        "AtomCavity",
        "AtomCavity",
        "A single cesium atom in a high-finesse cavity (Lynn, Birnbaum, Kimble 2005): \
         steady-state master equation at each position, mean dipole force, friction, \
         momentum diffusion, gravity, atom drops and heterodyne shot noise",
    );
    let unit = |name: &str, base: BaseUnit| UnitDefinition::si(name, base);
    md.units = cavity_units();
    md.units.extend([
        unit(
            "kg",
            BaseUnit {
                kg: 1,
                ..BaseUnit::one()
            },
        ),
        unit(
            "s",
            BaseUnit {
                s: 1,
                ..BaseUnit::one()
            },
        ),
        unit(
            "m/s",
            BaseUnit {
                m: 1,
                s: -1,
                ..BaseUnit::one()
            },
        ),
        unit(
            "m/s2",
            BaseUnit {
                m: 1,
                s: -2,
                ..BaseUnit::one()
            },
        ),
        unit(
            "K",
            BaseUnit {
                k: 1,
                ..BaseUnit::one()
            },
        ),
        unit(
            "N",
            BaseUnit {
                kg: 1,
                m: 1,
                s: -2,
                ..BaseUnit::one()
            },
        ),
        unit(
            "J",
            BaseUnit {
                kg: 1,
                m: 2,
                s: -2,
                ..BaseUnit::one()
            },
        ),
    ]);
    md.enumerations = vec![EnumerationType::new(
        "Motion",
        "Which degrees of freedom move",
        &[
            (
                "frozen",
                MOTION_FROZEN,
                "Atom held at its start position; forces, transmission and noise live",
            ),
            (
                "two_d",
                MOTION_TWO_D,
                "x held at an antinode (x = 0, vx = 0): the paper's section IV.E",
            ),
            ("three_d", MOTION_THREE_D, "Full three-dimensional motion"),
        ],
    )];
    let length = |var: Var, name: &str, start: f64, what: &str| {
        real(var, name)
            .parameter()
            .unit("m")
            .start(start)
            .describe(what)
    };
    let speed = |var: Var, name: &str, start: f64, what: &str| {
        real(var, name)
            .parameter()
            .unit("m/s")
            .start(start)
            .describe(what)
    };
    let out = |var: Var, name: &str, unit: &str, what: &str| {
        let v = real(var, name).output().describe(what);
        if unit.is_empty() {
            v
        } else {
            v.unit(unit)
        }
    };
    md.variables = vec![real(Var::Time, "time")
        .independent()
        .unit("s")
        .describe("Simulation time")];
    md.variables.extend(cavity_parameters(&CAVITY));
    md.variables.extend([
        real(Var::Mass, "mass").parameter().unit("kg").range(Some(0.0), None).start(p.cavity.mass).describe("Atomic mass m (133Cs: 132.905 u)"),
        enumeration(Var::Motion, "motion", "Motion").parameter().start_int(MOTION_THREE_D).describe("Which degrees of freedom move"),
        integer(Var::Seed, "seed").parameter().range_int(Some(0), None).start_int(p.seed as i32)
            .describe("Seed of the plant's one random stream (xoshiro256++ seeded by SplitMix64): drop, motion noise, shot noise"),
        integer(Var::Substeps, "substeps").parameter().range_int(Some(1), Some(1_000_000)).start_int((1e-6 / p.max_substep).round() as i32) // TODO(FMU layer rewrite): declare max_substep
            .describe("Dynamical substeps per communication step (stochastic velocity Verlet; the paper's Euler scheme used 3000 per us)"),
        boolean(Var::ShotNoise, "shot_noise").parameter().start_bool(p.shot_noise).describe("Add heterodyne shot noise to the detected transmission"),
        real(Var::DetectionEfficiency, "detection_efficiency").parameter().range(Some(0.0), Some(1.0)).start(p.detection_efficiency)
            .describe("Overall detection efficiency eta (0.3: the exlo trigger is reliable and 27 % of drops trigger; the paper's 20 nm/sqrt(Hz) would be 0.0154, see cavity-qed detection)"),
        boolean(Var::Drop, "drop").parameter().start_bool(true)
            .describe("Sample the start from the drop distribution (else use x0..vz0)"),
        length(Var::X0, "x0", 0.0, "Start position along the cavity axis (drop = false)"),
        length(Var::Y0, "y0", 0.0, "Start height above the axis (drop = false)"),
        length(Var::Z0, "z0", 0.0, "Start horizontal transverse position (drop = false)"),
        speed(Var::Vx0, "vx0", 0.0, "Start velocity along the axis (drop = false)"),
        speed(Var::Vy0, "vy0", 0.0, "Start vertical velocity (drop = false)"),
        speed(Var::Vz0, "vz0", 0.0, "Start horizontal transverse velocity (drop = false)"),
        real(Var::DropMotHeight, "drop_mot_height").parameter().unit("m").range(Some(0.0), None).start(d.mot_height)
            .describe("Height of the MOT above the cavity axis (free fall from rest)"),
        real(Var::DropTemperature, "drop_temperature").parameter().unit("K").range(Some(0.0), None).start(d.temperature)
            .describe("Temperature of the released atoms (thermal velocity spread)"),
        real(Var::DropStartHeight, "drop_start_height").parameter().unit("m").range(Some(0.0), None).start(d.start_height)
            .describe("Height above the axis where a drop starts"),
        real(Var::DropAperture, "drop_aperture").parameter().unit("m").range(Some(0.0), None).start(d.aperture)
            .describe("Full width in z of the aperture between the mirror substrates (z uniform over it)"),
        real(Var::EscapeRadius, "escape_radius").parameter().unit("m").range(Some(0.0), None).start(p.escape_radius)
            .describe("Distance from the axis beyond which an outward-moving atom is lost"),
        real(Var::CavityLength, "cavity_length").parameter().unit("m").range(Some(0.0), None).start(p.cavity_length)
            .describe("Mirror separation L: the atom is lost at |x| >= L/2"),
        real(Var::Gravity, "gravity").parameter().unit("m/s2").range(Some(0.0), None).start(p.gravity)
            .describe("Gravitational acceleration along -y"),
        integer(Var::TableIntervals, "table_intervals").parameter().range_int(Some(8), Some(100_000)).start_int(p.table_intervals as i32)
            .describe("Grid intervals of the coefficient tables over g in [0, g0]"),
        boolean(Var::Dissipation, "dissipation").parameter().start_bool(p.dissipation)
            .describe("Friction and momentum diffusion on (false: conservative motion in the mean force and gravity)"),
        real(Var::Drive, "drive").input().range(Some(0.0), Some(cavity_qed::params::MAX_DRIVE)).start(0.05)
            .describe("Drive: photons in the empty cavity on resonance, n = (epsilon/kappa)^2"),
        out(Var::Transmission, "transmission", "", "Detected transmission over the last step, photons (heterodyne, with shot noise when shot_noise)"),
        out(Var::TransmissionIdeal, "transmission_ideal", "", "|<a>|^2 at the current position, photons"),
        out(Var::X, "x", "m", "Position along the cavity axis"),
        out(Var::Y, "y", "m", "Vertical position (gravity along -y)"),
        out(Var::Z, "z", "m", "Horizontal transverse position"),
        out(Var::Rho, "rho", "m", "Distance from the cavity axis"),
        out(Var::RhoDot, "rho_dot", "m/s", "Radial velocity d(rho)/dt"),
        out(Var::Vx, "vx", "m/s", "Velocity along the axis"),
        out(Var::Vy, "vy", "m/s", "Vertical velocity"),
        out(Var::Vz, "vz", "m/s", "Horizontal transverse velocity"),
        out(Var::Coupling, "coupling", "", "Signed coupling g/g0 at the current position"),
        out(Var::Excited, "excited", "", "Excited-state population <s+s>"),
        out(Var::ForceX, "force_x", "N", "Mean dipole force, x"),
        out(Var::ForceY, "force_y", "N", "Mean dipole force, y"),
        out(Var::ForceZ, "force_z", "N", "Mean dipole force, z"),
        out(Var::KineticEnergy, "kinetic_energy", "J", "Kinetic energy m|v|^2/2"),
        out(Var::PotentialEnergy, "potential_energy", "J", "Effective dipole potential U(g) for the drive in force (gravity excluded)"),
        boolean(Var::Escaped, "escaped").output().describe("The atom has left the mode or hit a mirror (the run ends)"),
        integer(Var::FockStates, "fock_states").calculated_parameter()
            .describe("Fock truncation N chosen by convergence for the start drive"),
    ]);
    md
}
