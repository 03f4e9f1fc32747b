//! Choosing the Fock truncation N by convergence, so that the choice is a measured fact
//! and not a habit.

use crate::liouvillian::Rates;
use crate::params::{ParameterError, Parameters, MAX_FOCK_STATES, MIN_FOCK_STATES};
use crate::steady::{Solver, SteadyState};

/// The relative change between N and N+1 Fock states below which N is accepted.
pub const FOCK_TOLERANCE: f64 = 1e-9;

/// The couplings g/g0 at which convergence is checked: the strongest coupling and the
/// neighbourhood of the lower dressed-state resonance, where the cavity holds the most
/// photons.
const PROBES: [f64; 5] = [0.5, 0.8, 0.9, 0.95, 1.0];

/// The truncation in force for one drive level, and the evidence for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FockChoice {
    /// Number of Fock states N used (photon numbers 0..N−1).
    pub fock_states: usize,
    /// Largest relative change of any tabulated quantity between N and N+1 states, over
    /// the probe couplings (each quantity scaled by its largest magnitude there).
    pub change_to_next: f64,
    /// Whether N was chosen automatically (`false`: fixed by the user and checked).
    pub automatic: bool,
}

fn quantities(s: &SteadyState) -> [f64; 7] {
    [
        s.a.re,
        s.a.im,
        s.photons,
        s.excited,
        s.x_mean,
        s.diffusion,
        s.friction,
    ]
}

/// Steady states at the probe couplings for `fock` states.
fn probe(p: &Parameters, drive: f64, fock: usize) -> Vec<[f64; 7]> {
    let mut solver = Solver::new(fock);
    PROBES
        .iter()
        .map(|&f| {
            let r = Rates::new(p, f * p.g0, drive);
            quantities(
                &solver
                    .solve(&r)
                    .expect("the bordered Liouvillian is nonsingular"),
            )
        })
        .collect()
}

/// Largest change between two probe sets, each quantity relative to its largest magnitude.
fn change(a: &[[f64; 7]], b: &[[f64; 7]]) -> f64 {
    (0..7)
        .map(|q| {
            let scale = a.iter().chain(b).map(|v| v[q].abs()).fold(0.0, f64::max);
            if scale == 0.0 {
                return 0.0;
            }
            a.iter()
                .zip(b)
                .map(|(x, y)| (x[q] - y[q]).abs() / scale)
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Chooses (or checks the user's) Fock truncation for `drive`.
///
/// With `p.fock_states == None` this returns the smallest N whose results change by less
/// than [`FOCK_TOLERANCE`] when one more state is added. With a fixed N it checks that N
/// meets the same tolerance and rejects it otherwise, naming the smallest N that would.
pub fn choose_fock(p: &Parameters, drive: f64) -> Result<FockChoice, ParameterError> {
    let start = p
        .fock_states
        .unwrap_or(MIN_FOCK_STATES + 1)
        .max(MIN_FOCK_STATES);
    let mut n = start;
    let mut here = probe(p, drive, n);
    loop {
        if n >= MAX_FOCK_STATES {
            return Err(ParameterError {
                name: "drive",
                value: drive,
                allowed: format!("a drive for which {MAX_FOCK_STATES} Fock states converge"),
            });
        }
        let next = probe(p, drive, n + 1);
        let c = change(&here, &next);
        if c < FOCK_TOLERANCE {
            return Ok(FockChoice {
                fock_states: n,
                change_to_next: c,
                automatic: p.fock_states.is_none(),
            });
        }
        if let Some(fixed) = p.fock_states {
            // Find the smallest sufficient N to name it in the error.
            let needed = choose_fock(
                &Parameters {
                    fock_states: None,
                    ..*p
                },
                drive,
            )?
            .fock_states;
            return Err(ParameterError {
                name: "fock_states",
                value: fixed as f64,
                allowed: format!(
                    ">= {needed} for drive {drive} (with {fixed} states the results still change by {c:.1e} relative; tolerance {FOCK_TOLERANCE:.0e})"
                ),
            });
        }
        n += 1;
        here = next;
    }
}
