//! The feedback controller of Lynn, Birnbaum & Kimble, "Strategies for real-time position
//! control of a single atom in cavity QED" (2005), sections III and IV, as pure logic: one
//! [`Controller::step`] per sample of the transmission record (Δt = 1 µs by default).
//!
//! ```text
//! T ─┬─► RC low-pass (100 kHz) ──► T_f ──► table T→ρ (level in force) ──► ρ_est
//!    │                                                                     │
//!    └─► RC low-pass (10 kHz) ──► T_trig ──► trigger (exlo → high)   LSQ slope over N
//!                                                                          ▼
//! ρ̇_true ─► box filter (10 µs) ─────────────► strategy ◄────────────── ρ̇_est
//!                                                ▼
//!                                          drive level
//! ```
//!
//! # Building and stepping
//!
//! ```
//! use feedback::{Controller, Inputs, Level, LevelTables, Params};
//! // Per-level T(ρ) maps at an antinode: (ρ \[m\], T \[photons\]) sorted by ρ from 0. A toy
//! // map peaking at ρ = 4.5 µm here; the physics crate supplies the real ones.
//! let w0 = 14e-6;
//! let map = |n: f64| move |rho: f64| {
//!     n * (0.03 + (-(rho - 0.32 * w0).powi(2) / (0.4 * w0).powi(2)).exp())
//! };
//! let mut tables = LevelTables::new();
//! for (level, n) in [(Level::ExLo, 0.05), (Level::Lo, 0.15), (Level::Hi, 0.3)] {
//!     tables.insert_fn(level, map(n), 2.0 * w0, 401)?;
//! }
//! let mut c = Controller::new(Params::default(), tables)?;
//! let out = c.step(&Inputs { time: 0.0, transmission: 0.002, rho_true: 20e-6, rho_dot_true: 0.0 })?;
//! assert!(!out.triggered);
//! let restored = Controller::restore(c.snapshot())?;
//! assert_eq!(restored, c);
//! # Ok::<(), feedback::Error>(())
//! ```
//!
//! # Reproducing the estimators with scipy / numpy
//!
//! For a run of inputs `T[k]` (every step's `transmission`) and outputs, with
//! `dt = params.dt`, `fc = params.lowpass_cutoff`, `fc_trig = params.trigger_cutoff`,
//! `thr = params.trigger_threshold`, `N = slope_window / dt`, and `k0` the trigger sample
//! (the first `k` with `triggered`):
//!
//! ```python
//! import numpy as np, scipy.signal
//! def rc(fc, T):                                     # the RC low-pass from rest
//!     alpha = -np.expm1(-2*np.pi*fc*dt)              # = Controller::lowpass_alpha()
//!     return scipy.signal.lfilter([alpha], [1.0, -np.exp(-2*np.pi*fc*dt)], T)  # zi=None
//! Tf = rc(fc, T)          # transmission_filtered[k] == Tf[k] for every k
//! Ttrig = rc(fc_trig, T)  # transmission_trigger[k] == Ttrig[k] for every k (it keeps
//!                         # running after the trigger); alpha = trigger_lowpass_alpha()
//! k0 = np.argmax(Ttrig > thr)                        # if any(Ttrig > thr), else no trigger
//! for k in range(k0 + 1, len(T)):                    # ≥ 2 samples since the trigger
//!     n = min(k - k0 + 1, N)                         # the window fills from the trigger
//!     y = rho_est[k - n + 1 : k + 1]                 # the controller's own rho_est output
//!     slope = np.polyfit(dt*np.arange(n), y, 1)[0]   # == rho_dot_est[k]
//! # rho_dot_est[k] == 0 for k <= k0 (before the trigger, and at it: a single sample);
//! # window_ready[k] is (k - k0 + 1 >= N).
//! ```
//!
//! `rho_dot_est` is the exact least-squares slope of the f64 samples to ≤ 2 ulps (checked
//! against rational arithmetic). polyfit (an SVD solve) agrees to 1e-12 relative except on
//! windows whose slope is ~10³ below typical, where its own rounding floor,
//! ≈ 1e-16 · max|y| / (N Δt), dominates: compare with
//! `abs(a - b) <= 1e-12*abs(b) + 1e-14*max|y|/(N*dt)` (see
//! `tests/python/test_feedback_reference.py`). The lfilter calls above reproduce
//! `transmission_filtered` and `transmission_trigger` bit for bit.
//!
//! ρ_est itself is the linear interpolation of the filtered transmission on the outer
//! branch of the table of the level in force during the sample (the previous step's
//! `level`, exlo up to and including the trigger sample): see [`lookup`].
//!
//! # Modules
//!
//! - [`params`]: parameters, defaults, validation;
//! - [`lowpass`]: the RC filter (discretisation, initial condition), used twice: the
//!   estimator's (`lowpass_cutoff`) and the trigger's (`trigger_cutoff`);
//! - [`lookup`]: T → ρ tables (branch choice, clamping);
//! - [`slope`]: the O(1), drift-free least-squares slope;
//! - [`boxcar`]: the moving average for perfect sensing;
//! - [`strategy`]: the hysteresis and the six strategies (the wait-cycle reading);
//! - [`estimator`]: the model-based estimator of the `model_based` strategy: its model,
//!   and the extended Kalman filter;
//! - [`particle`]: its particle filter (`estimator_particles` > 0);
//! - [`controller`]: the per-sample pipeline and its inputs/outputs;
//! - FMU state: [`Controller::snapshot`], [`Controller::restore`] (a serde value).

#![forbid(unsafe_code)]

pub mod boxcar;
pub mod cavity;
pub mod controller;
mod dd;
pub mod error;
pub mod estimator;
pub mod lookup;
pub mod lowpass;
pub mod params;
pub mod particle;
pub mod slope;
mod snapshot;
pub mod strategy;

pub use controller::{Controller, Inputs, Outputs};
pub use error::Error;
pub use lookup::{Clamp, LevelTables, TransmissionMap};
pub use params::{Level, Params, Samples, Strategy};
pub use snapshot::Snapshot;
