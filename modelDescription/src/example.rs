//! The example table used by the export layer's tests and `Fmi2Example.fmu`: a
//! stochastic Dahlquist (Ornstein-Uhlenbeck) model dx = (-k·x + u) dt + σ dW with
//! every kind of variable the real FMUs use (Real/Integer/Boolean/Enumeration;
//! parameter, tunable parameter, calculated parameter, input, outputs, independent).

use crate::types::*;

crate::var_enum! {
    /// Variables of the example model; the discriminant is the value reference.
    pub enum Var {
        /// simulation time \[s\]
        Time = 0,
        /// decay rate k [1/s]
        K = 1,
        /// initial value x(t0)
        X0 = 2,
        /// noise amplitude σ [1/√s]
        Sigma = 3,
        /// seed of the ChaCha8 noise stream
        Seed = 4,
        /// integration method (enumeration `Method`)
        Method = 5,
        /// end the simulation early at `t_end`
        EndEarly = 6,
        /// time of the early end \[s\]
        TEnd = 7,
        /// input drive u [1/s]
        U = 8,
        /// state x
        X = 9,
        /// number of completed steps
        Steps = 10,
        /// x < x0/2
        BelowHalf = 11,
        /// time constant τ = 1/k \[s\]
        Tau = 12,
        /// test hook: panic inside step number n (0: never)
        PanicAtStep = 13,
    }
}

/// `Method` item values.
pub const METHOD_EULER: i32 = 1;
/// `Method` item values.
pub const METHOD_EXACT: i32 = 2;

/// The example's table.
pub fn model_description() -> ModelDescription {
    let mut md = ModelDescription::new(
        "Fmi2Example",
        "Fmi2Example",
        "Stochastic Dahlquist test model dx = (-k x + u) dt + sigma dW (fmi2-export example)",
    );
    md.units = vec![
        UnitDefinition::si(
            "s",
            BaseUnit {
                s: 1,
                ..BaseUnit::one()
            },
        ),
        UnitDefinition::si(
            "1/s",
            BaseUnit {
                s: -1,
                ..BaseUnit::one()
            },
        ),
    ];
    md.enumerations = vec![EnumerationType::new(
        "Method",
        "Integration method",
        &[
            ("explicitEuler", METHOD_EULER, "Euler-Maruyama"),
            ("exact", METHOD_EXACT, "Exact Ornstein-Uhlenbeck transition"),
        ],
    )];
    md.variables = vec![
        real(Var::Time, "time")
            .independent()
            .unit("s")
            .describe("Simulation time"),
        real(Var::K, "k")
            .parameter()
            .unit("1/s")
            .range(Some(1e-6), Some(1e9))
            .start(1e3)
            .describe("Decay rate k"),
        real(Var::X0, "x0")
            .parameter()
            .start(1.0)
            .describe("Initial value x(t0)"),
        real(Var::Sigma, "sigma")
            .tunable_parameter()
            .range(Some(0.0), None)
            .start(0.0)
            .describe("Noise amplitude sigma (tunable)"),
        integer(Var::Seed, "seed")
            .parameter()
            .range_int(Some(0), None)
            .start_int(1)
            .describe("Seed of the ChaCha8 noise stream"),
        enumeration(Var::Method, "method", "Method")
            .parameter()
            .start_int(METHOD_EXACT)
            .describe("Integration method"),
        boolean(Var::EndEarly, "end_early")
            .parameter()
            .start_bool(false)
            .describe("End the simulation at t_end (fmi2Discard + fmi2Terminated)"),
        real(Var::TEnd, "t_end")
            .parameter()
            .unit("s")
            .range(Some(0.0), None)
            .start(5e-4)
            .describe("Time of the early end"),
        real(Var::U, "u")
            .input()
            .unit("1/s")
            .range(Some(-1e6), Some(1e6))
            .start(0.0)
            .describe("Drive u <\"input\"> & more"),
        real(Var::X, "x").output().describe("State x"),
        integer(Var::Steps, "steps")
            .output()
            .describe("Number of completed steps"),
        boolean(Var::BelowHalf, "below_half")
            .output()
            .describe("x < x0/2"),
        real(Var::Tau, "tau")
            .calculated_parameter()
            .unit("s")
            .describe("Time constant 1/k"),
        integer(Var::PanicAtStep, "panic_at_step")
            .parameter()
            .range_int(Some(0), None)
            .start_int(0)
            .describe(
                "Test hook: panic inside step number n to exercise the panic guard (0: never)",
            ),
    ];
    md
}
