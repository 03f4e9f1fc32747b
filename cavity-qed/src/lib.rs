//! Cavity-QED physics core for the single-atom feedback simulation of Lynn, Birnbaum and
//! Kimble (2005): the steady-state master equation at each atomic position, the mean
//! dipole force, friction and momentum diffusion, coefficient tables over the coupling g
//! and their interpolation over the drive (the coefficient surface),
//! the antinode maps T(ρ) and U(ρ), the trap they form, and the plant: the atom's motion,
//! drops, detection and escape.
//!
//! Conventions (see the README's physics section): rates in rad/s, ħ = 1 inside
//! the Liouvillian, SI units everywhere else.
#![forbid(unsafe_code)]

pub mod banded;
pub mod cache;
pub mod detection;
pub mod drop;
pub mod fock;
pub mod geometry;
pub mod liouvillian;
pub mod maps;
pub mod params;
pub mod plant;
pub mod steady;
pub mod store;
pub mod surface;
pub mod table;
pub mod trap;

pub use cache::{shared_surface, shared_table};
pub use drop::DropDistribution;
pub use fock::{choose_fock, FockChoice, FOCK_TOLERANCE};
pub use geometry::{Local, Mechanics, Mode};
pub use maps::{antinode_map, AntinodeSample};
pub use params::{
    validate_drive, ParameterError, Parameters, AMU as AMU_KG, HBAR, K_B, TWO_PI_MHZ,
};
pub use plant::{
    MotionMode, Plant, PlantParameters, PlantState, Sample, SampleOutcome, StateError,
};
pub use steady::{Solver, SteadyState};
pub use surface::{CoefficientSurface, DriveTable};
pub use table::{CoefficientTable, Coefficients, DEFAULT_INTERVALS};
pub use trap::Trap;
