//! The table of `FeedbackController.fmu`: the feedback controller of Lynn, Birnbaum &
//! Kimble (2005), sections III–IV (crate `feedback`), as an FMI 2.0 Co-Simulation slave
//! taking one controller sample per `dt` (1 µs) of communication step.
//!
//! Inputs are the plant's detected transmission and (for the perfect-sensing strategy and
//! diagnostics) its true radial position and velocity; the output `drive` is the probe
//! level for the next interval. Parameter names are the fields of `feedback::Params` and
//! the seven shared cavity parameters of [`crate::cavity`] (the plant's names), from which
//! the controller builds its own T → ρ lookup tables.
//!
//! Enumeration values equal `feedback::Level::index` / `feedback::Strategy::index`, so
//! the numbers in the controller's error messages are the FMU's enumeration values.

use crate::cavity::{cavity_parameters, cavity_units, CavityVars};
use crate::types::*;

crate::var_enum! {
    /// Variables of the feedback controller; the discriminant is the value reference.
    pub enum Var {
        /// simulation time \[s\]
        Time = 0,
        /// detected transmission T \[photons\] (noisy; may be negative)
        Transmission = 1,
        /// true radial distance ρ from the cavity axis \[m\] (diagnostics only)
        RhoTrue = 2,
        /// true radial velocity ρ̇ \[m/s\] (perfect-sensing strategy)
        RhoDotTrue = 3,
        /// drive in force for the next interval \[photons in the empty cavity on resonance\]
        Drive = 10,
        /// low-pass filtered transmission T_f \[photons\]
        TransmissionFiltered = 11,
        /// ρ_est from the lookup table \[m\]
        RhoEst = 12,
        /// ρ̇_est, least-squares slope of ρ_est over the window \[m/s\]
        RhoDotEst = 13,
        /// the trigger has fired
        Triggered = 14,
        /// time of the trigger sample \[s\] (−1 before the trigger)
        TriggerTime = 15,
        /// drive level in force (enumeration `Level`)
        Level = 16,
        /// number of level changes so far, the trigger's included
        SwitchCount = 17,
        /// the last sample's lookup clamped T_f to the table's range
        Clamped = 18,
        /// number of clamped lookups so far
        ClampCount = 19,
        /// the slope window holds N samples since the trigger
        WindowReady = 20,
        /// most recent wait-cycle cycle length \[s\] (−1 before the first)
        CycleLength = 21,
        /// box-filtered true ρ̇ \[m/s\] (the perfect-sensing signal)
        RhoDotTrueFiltered = 22,
        /// the trigger filter's output T_trig \[photons\] (RC low-pass at trigger_cutoff)
        TransmissionTrigger = 23,
        /// switching strategy (enumeration `Strategy`)
        Strategy = 30,
        /// sampling interval Δt \[s\]
        Dt = 31,
        /// RC low-pass cut-off f_c \[Hz\]
        LowpassCutoff = 32,
        /// least-squares slope window \[s\]
        SlopeWindow = 33,
        /// trigger threshold on T_trig \[photons\]
        TriggerThreshold = 34,
        /// drive of exlo \[photons\]
        NExlo = 35,
        /// drive of lo \[photons\]
        NLo = 36,
        /// drive of hi \[photons\]
        NHi = 37,
        /// drive of exhi \[photons\]
        NExhi = 38,
        /// level held by the constant strategy (enumeration `Level`)
        ConstantLevel = 39,
        /// deep level of a switching pair (enumeration `Level`)
        LevelHigh = 40,
        /// shallow level of a switching pair (enumeration `Level`)
        LevelLow = 41,
        /// open-loop switching interval \[s\]
        OpenLoopPeriod = 42,
        /// hysteresis limit lim \[m/s\]
        Lim = 43,
        /// hysteresis asymmetry δ \[m/s\]
        Delta = 44,
        /// box filter length of perfect sensing \[s\]
        BoxFilter = 45,
        /// delay of wait-cycle's forced first switch \[s\]
        InitialSwitchDelay = 46,
        /// wait-cycle offset \[s\]
        WaitOffset = 47,
        /// cut-off of the trigger's RC low-pass \[Hz\]
        TriggerCutoff = 48,
        /// peak coupling g0 \[rad/s\]
        G0 = 50,
        /// cavity field decay rate κ \[rad/s\]
        Kappa = 51,
        /// atomic dipole decay rate γ \[rad/s\]
        Gamma = 52,
        /// cavity detuning ωc − ωa \[rad/s\]
        DetuningCavity = 53,
        /// probe detuning ωp − ωa \[rad/s\]
        DetuningProbe = 54,
        /// wavelength λ \[m\]
        Wavelength = 55,
        /// mode waist w0 \[m\]
        Waist = 56,
    }
}

/// The variants of the shared cavity parameters.
pub const CAVITY: CavityVars<Var> = CavityVars {
    g0: Var::G0,
    kappa: Var::Kappa,
    gamma: Var::Gamma,
    detuning_cavity: Var::DetuningCavity,
    detuning_probe: Var::DetuningProbe,
    wavelength: Var::Wavelength,
    waist: Var::Waist,
};

/// `Level` items (= `feedback::Level::index`).
pub const LEVEL_EXLO: i32 = 0;
/// See [`LEVEL_EXLO`].
pub const LEVEL_LO: i32 = 1;
/// See [`LEVEL_EXLO`].
pub const LEVEL_HI: i32 = 2;
/// See [`LEVEL_EXLO`].
pub const LEVEL_EXHI: i32 = 3;

/// `Strategy` items (= `feedback::Strategy::index`).
pub const STRATEGY_CONSTANT: i32 = 0;
/// See [`STRATEGY_CONSTANT`].
pub const STRATEGY_OPEN_LOOP: i32 = 1;
/// See [`STRATEGY_CONSTANT`].
pub const STRATEGY_NAIVE: i32 = 2;
/// See [`STRATEGY_CONSTANT`].
pub const STRATEGY_PERFECT_SENSING: i32 = 3;
/// See [`STRATEGY_CONSTANT`].
pub const STRATEGY_WAIT_CYCLE: i32 = 4;

/// What `trigger_time` and `cycle_length` read before there is one \[s\]. Finite (many
/// importers reject NaN outputs); `triggered` is the authoritative flag.
pub const NOT_YET: f64 = -1.0;

/// The largest drive level accepted \[photons\] (the physics core's `MAX_DRIVE`).
const MAX_DRIVE: f64 = cavity_qed::params::MAX_DRIVE;

/// The controller's table.
pub fn model_description() -> ModelDescription {
    let mut md = ModelDescription::new(
        "FeedbackController",
        "FeedbackController",
        "Real-time feedback on a single atom in cavity QED (Lynn, Birnbaum & Kimble 2005, \
         sections III-IV): RC low-pass, T -> rho lookup, least-squares slope, a slower RC \
         low-pass for the trigger, switching strategies; one sample per dt",
    );
    let si = |name: &str, base: BaseUnit| UnitDefinition::si(name, base);
    md.units = vec![
        si(
            "s",
            BaseUnit {
                s: 1,
                ..BaseUnit::one()
            },
        ),
        si(
            "Hz",
            BaseUnit {
                s: -1,
                ..BaseUnit::one()
            },
        ),
        si(
            "m/s",
            BaseUnit {
                m: 1,
                s: -1,
                ..BaseUnit::one()
            },
        ),
    ];
    md.units.extend(cavity_units());
    md.enumerations = vec![
        EnumerationType::new(
            "Level",
            "Probe drive level (paper section IV)",
            &[
                (
                    "exlo",
                    LEVEL_EXLO,
                    "Weak detection probe before the trigger",
                ),
                ("lo", LEVEL_LO, "Shallow trapping level"),
                ("hi", LEVEL_HI, "Deep trapping level"),
                (
                    "exhi",
                    LEVEL_EXHI,
                    "Extra-deep trapping level (2D, section IV.E)",
                ),
            ],
        ),
        EnumerationType::new(
            "Strategy",
            "Switching strategy (paper Table I)",
            &[
                (
                    "constant",
                    STRATEGY_CONSTANT,
                    "Hold constant_level after the trigger",
                ),
                (
                    "open_loop",
                    STRATEGY_OPEN_LOOP,
                    "Switch level_high <-> level_low every open_loop_period (O1-O4)",
                ),
                (
                    "naive",
                    STRATEGY_NAIVE,
                    "Asymmetric hysteresis on rho_dot_est (section IV.B)",
                ),
                (
                    "perfect_sensing",
                    STRATEGY_PERFECT_SENSING,
                    "The same hysteresis on the box-filtered true rho_dot (section IV.A)",
                ),
                (
                    "wait_cycle",
                    STRATEGY_WAIT_CYCLE,
                    "One forced switch, then wait (previous cycle - wait_offset) after each \
                     crossing (C1/C2, section IV.C)",
                ),
            ],
        ),
    ];

    // Start values are the controller's own defaults (the paper's), so they cannot drift.
    let d = feedback::Params::default();
    let duration = |var: Var, name: &str, start: f64, what: &str| {
        real(var, name)
            .parameter()
            .unit("s")
            .range(Some(0.0), None)
            .start(start)
            .describe(what)
    };
    let photons = |var: Var, name: &str, start: f64, what: &str| {
        real(var, name)
            .parameter()
            .range(Some(0.0), Some(MAX_DRIVE))
            .start(start)
            .describe(what)
    };
    let level_param = |var: Var, name: &str, start: i32, what: &str| {
        enumeration(var, name, "Level")
            .parameter()
            .start_int(start)
            .describe(what)
    };

    md.variables = vec![
        real(Var::Time, "time")
            .independent()
            .unit("s")
            .describe("Simulation time"),
        // Inputs.
        real(Var::Transmission, "transmission")
            .input()
            .start(0.0)
            .describe(
                "Detected transmission T [photons]; noisy and legally negative, any finite value",
            ),
        real(Var::RhoTrue, "rho_true")
            .input()
            .unit("m")
            .start(0.0)
            .describe("True distance rho from the cavity axis (diagnostics only)"),
        real(Var::RhoDotTrue, "rho_dot_true")
            .input()
            .unit("m/s")
            .start(0.0)
            .describe("True radial velocity rho_dot (perfect-sensing strategy)"),
        // Outputs.
        real(Var::Drive, "drive")
            .output()
            .variability(Variability::Discrete)
            .describe(
                "Drive in force for the next interval [photons in the empty cavity on \
                 resonance]; n_exlo until the trigger",
            ),
        real(Var::TransmissionFiltered, "transmission_filtered")
            .output()
            .variability(Variability::Discrete)
            .describe("RC low-pass filtered transmission T_f [photons]; 0 before the first step"),
        real(Var::RhoEst, "rho_est")
            .output()
            .variability(Variability::Discrete)
            .unit("m")
            .describe(
                "rho_est: T_f through the outer-branch table of the level in force during the \
                 sample (rho_max of the table before the first step)",
            ),
        real(Var::RhoDotEst, "rho_dot_est")
            .output()
            .variability(Variability::Discrete)
            .unit("m/s")
            .describe(
                "rho_dot_est: least-squares slope of rho_est over the window (0 before two \
                 samples since the trigger)",
            ),
        real(Var::TransmissionTrigger, "transmission_trigger")
            .output()
            .variability(Variability::Discrete)
            .describe(
                "Trigger filter output T_trig [photons]: T through the RC low-pass at \
                 trigger_cutoff, compared with trigger_threshold at exlo; 0 before the first \
                 step",
            ),
        boolean(Var::Triggered, "triggered")
            .output()
            .describe("The trigger has fired (T_trig exceeded trigger_threshold)"),
        real(Var::TriggerTime, "trigger_time")
            .output()
            .variability(Variability::Discrete)
            .unit("s")
            .describe("Time of the trigger sample; -1 before the trigger (read triggered)"),
        enumeration(Var::Level, "level", "Level")
            .output()
            .describe("Drive level in force for the next interval"),
        integer(Var::SwitchCount, "switch_count")
            .output()
            .describe("Number of level changes so far, the trigger's exlo -> high included"),
        boolean(Var::Clamped, "clamped")
            .output()
            .describe("The last sample's lookup clamped T_f to the table's range"),
        integer(Var::ClampCount, "clamp_count")
            .output()
            .describe("Number of clamped lookups so far"),
        boolean(Var::WindowReady, "window_ready")
            .output()
            .describe("The slope window holds slope_window/dt samples since the trigger"),
        real(Var::CycleLength, "cycle_length")
            .output()
            .variability(Variability::Discrete)
            .unit("s")
            .describe("Most recent wait-cycle cycle length; -1 before the first is measured"),
        real(Var::RhoDotTrueFiltered, "rho_dot_true_filtered")
            .output()
            .variability(Variability::Discrete)
            .unit("m/s")
            .describe("Box-filtered true rho_dot (the perfect-sensing signal)"),
        // Controller parameters.
        enumeration(Var::Strategy, "strategy", "Strategy")
            .parameter()
            .start_int(STRATEGY_WAIT_CYCLE)
            .describe("Switching strategy (default wait_cycle: the paper's C1/C2)"),
        real(Var::Dt, "dt")
            .parameter()
            .unit("s")
            .range(Some(0.0), None)
            .start(d.dt)
            .describe(
                "Sampling interval: one controller sample per dt; communication steps must be \
                 whole multiples of it",
            ),
        real(Var::LowpassCutoff, "lowpass_cutoff")
            .parameter()
            .unit("Hz")
            .range(Some(0.0), None)
            .start(d.lowpass_cutoff)
            .describe("Cut-off of the RC low-pass on the transmission (paper: 100 kHz)"),
        duration(
            Var::SlopeWindow,
            "slope_window",
            d.slope_window,
            "Least-squares slope window, a whole number >= 2 of dt (paper: 30-40 us)",
        ),
        real(Var::TriggerThreshold, "trigger_threshold")
            .parameter()
            .range(Some(0.0), None)
            .start(d.trigger_threshold)
            .describe(
                "Trigger threshold on transmission_trigger [photons] (0.02: 7.4 sigma of its \
                 empty-cavity shot noise at detection efficiency 0.4, 5.6 at 0.3)",
            ),
        real(Var::TriggerCutoff, "trigger_cutoff")
            .parameter()
            .unit("Hz")
            .range(Some(0.0), None)
            .start(d.trigger_cutoff)
            .describe(
                "Cut-off of the trigger's own RC low-pass on the transmission (10 kHz, tau = \
                 16 us: a few times faster than an atom's transit of the mode centre, shot \
                 noise 0.18 of its per-sample value)",
            ),
        photons(
            Var::NExlo,
            "n_exlo",
            d.n_exlo,
            "Drive of exlo [photons in the empty cavity on resonance] (paper: 0.05)",
        ),
        photons(
            Var::NLo,
            "n_lo",
            d.n_lo,
            "Drive of lo [photons] (paper: 0.15)",
        ),
        photons(
            Var::NHi,
            "n_hi",
            d.n_hi,
            "Drive of hi [photons] (paper: 0.3)",
        ),
        photons(
            Var::NExhi,
            "n_exhi",
            d.n_exhi,
            "Drive of exhi [photons] (paper 2D: 0.6)",
        ),
        level_param(
            Var::ConstantLevel,
            "constant_level",
            LEVEL_HI,
            "Level the constant strategy holds after the trigger (not exlo)",
        ),
        level_param(
            Var::LevelHigh,
            "level_high",
            LEVEL_HI,
            "Deep level of a switching pair, put in force by the trigger (not exlo)",
        ),
        level_param(
            Var::LevelLow,
            "level_low",
            LEVEL_LO,
            "Shallow level of a switching pair (not exlo, not level_high)",
        ),
        duration(
            Var::OpenLoopPeriod,
            "open_loop_period",
            d.open_loop_period,
            "Open-loop switching interval (O1/O2: 45 us, O3/O4: 35 us)",
        ),
        real(Var::Lim, "lim")
            .parameter()
            .unit("m/s")
            .range(Some(0.0), None)
            .start(d.lim)
            .describe("Hysteresis limit lim: low -> high when rho_dot rises through +lim"),
        real(Var::Delta, "delta")
            .parameter()
            .unit("m/s")
            .range(Some(0.0), None)
            .start(d.delta)
            .describe(
                "Hysteresis asymmetry: high -> low when rho_dot falls through -(lim + delta)",
            ),
        duration(
            Var::BoxFilter,
            "box_filter",
            d.box_filter,
            "Box filter on the true rho_dot for perfect sensing (paper: 10 us)",
        ),
        duration(
            Var::InitialSwitchDelay,
            "initial_switch_delay",
            d.initial_switch_delay,
            "Delay of wait-cycle's one forced high -> low switch after the trigger (45 us)",
        ),
        duration(
            Var::WaitOffset,
            "wait_offset",
            d.wait_offset,
            "Wait-cycle offset: a crossing schedules its switch (previous cycle - this) later",
        ),
    ];
    md.variables.extend(cavity_parameters(&CAVITY));
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_valid_and_matches_the_var_enum() {
        let md = model_description();
        assert!(md.validate().is_empty(), "{:#?}", md.validate());
        assert!(crate::check_var_enum::<Var>(&md).is_empty());
    }
}
