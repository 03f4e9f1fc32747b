//! The plant's dynamic state as a serde value: what a saved FMU state carries (the FMU
//! layer encodes it with `postcard`), and what [`Plant::set_state`] restores so that a run
//! continues bit for bit.
//!
//! Parameters and coefficient tables are not part of it: a state is restored into a plant
//! built from the same [`PlantParameters`], whose tables come from the process-wide cache
//! ([`crate::shared_surface`]); only the drive in force is recorded, to select them.

use super::{generator, Plant, PlantParameters, PlantRng, Sample};
use crate::params::ParameterError;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Everything of a plant that changes during a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Position (x, y, z) \[m\].
    pub position: [f64; 3],
    /// Velocity (vx, vy, vz) \[m/s\].
    pub velocity: [f64; 3],
    /// The last sample's transmissions.
    pub last: Sample,
    /// The drive in force as given \[photons, counted under the cavity's drive
    /// reference\].
    pub drive: f64,
    /// Whether the atom has been lost.
    pub escaped: bool,
    /// The random stream, mid-run.
    pub rng: PlantRng,
}

/// A state that cannot be restored.
#[derive(Clone, Debug, PartialEq)]
pub enum StateError {
    /// A position or velocity component that is not finite.
    NotFinite {
        /// `x`, `y`, `z`, `vx`, `vy` or `vz`.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// The generator's all-zero state, which no seed reaches (see
    /// [`generator::is_degenerate`]).
    DegenerateGenerator,
    /// The drive in the state, or the parameters of [`Plant::from_state`], are invalid.
    Parameter(ParameterError),
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StateError::NotFinite { name, value } => {
                write!(f, "plant state: {name} = {value} is not finite")
            }
            StateError::DegenerateGenerator => {
                f.write_str("plant state: the random generator state is all zero")
            }
            StateError::Parameter(e) => write!(f, "plant state: {e}"),
        }
    }
}

impl std::error::Error for StateError {}

impl From<ParameterError> for StateError {
    fn from(e: ParameterError) -> Self {
        StateError::Parameter(e)
    }
}

impl Plant {
    /// The dynamic state: with the same parameters, [`Plant::set_state`] or
    /// [`Plant::from_state`] continue the run bit for bit.
    pub fn state(&self) -> PlantState {
        PlantState {
            position: self.r,
            velocity: self.v,
            last: self.last,
            drive: self.level,
            escaped: self.escaped,
            rng: self.rng.clone(),
        }
    }

    /// Restores `state` into this plant (which must have been built with the parameters
    /// of the run that produced it). Nothing changes on error.
    pub fn set_state(&mut self, state: &PlantState) -> Result<(), StateError> {
        let names = ["x", "y", "z", "vx", "vy", "vz"];
        let values = state.position.iter().chain(&state.velocity);
        if let Some((name, &value)) = names.into_iter().zip(values).find(|(_, v)| !v.is_finite()) {
            return Err(StateError::NotFinite { name, value });
        }
        if generator::is_degenerate(&state.rng) {
            return Err(StateError::DegenerateGenerator);
        }
        self.set_drive(state.drive)?;
        self.r = state.position;
        self.v = state.velocity;
        self.last = state.last;
        self.escaped = state.escaped;
        self.rng = state.rng.clone();
        self.local = self.mechanics(self.r);
        Ok(())
    }

    /// A plant with parameters `p` in `state` (its tables from the shared cache).
    pub fn from_state(p: PlantParameters, state: &PlantState) -> Result<Self, StateError> {
        let mut plant = Plant::new(p, state.drive)?;
        plant.set_state(state)?;
        Ok(plant)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::MotionMode;

    fn trapped(seed: u64) -> PlantParameters {
        PlantParameters {
            seed,
            drop: None,
            position: [20e-9, 2e-6, -1e-6],
            velocity: [0.05, 0.02, 0.0],
            ..PlantParameters::default()
        }
    }

    #[test]
    fn a_restored_state_continues_bit_for_bit_at_a_constant_drive() {
        let p = trapped(4);
        let mut original = Plant::new(p, 0.3).unwrap();
        for _ in 0..30 {
            original.step(0.3, 1e-6).unwrap();
        }
        let bytes = postcard::to_allocvec(&original.state()).unwrap();
        let state: PlantState = postcard::from_bytes(&bytes).unwrap();
        let mut restored = Plant::from_state(p, &state).unwrap();
        for _ in 0..30 {
            original.step(0.3, 1e-6).unwrap();
            restored.step(0.3, 1e-6).unwrap();
            assert_eq!(original.position(), restored.position());
            assert_eq!(original.velocity(), restored.velocity());
            assert_eq!(original.sample(), restored.sample());
        }
        assert_eq!(original.state(), restored.state());
    }

    #[test]
    fn postcard_round_trips_every_f64_bit_pattern_and_the_generator() {
        let plant = Plant::new(
            PlantParameters {
                motion: MotionMode::TwoD,
                ..trapped(9)
            },
            0.6,
        )
        .unwrap();
        let mut state = plant.state();
        // Values an encoding could lose: signed zero, subnormals, extremes, NaN payloads
        // (the transmissions are not validated on restore).
        let odd = [
            -0.0,
            f64::MIN_POSITIVE / 3.0,
            -f64::MAX,
            f64::EPSILON,
            1e-300,
            std::f64::consts::PI,
        ];
        state.position = [odd[0], odd[1], odd[2]];
        state.velocity = [odd[3], odd[4], odd[5]];
        state.last.transmission = f64::from_bits(0x7ff8_dead_beef_0001);
        state.last.transmission_ideal = f64::from_bits(0xfff0_0000_0000_0007);
        state.escaped = true;
        let bytes = postcard::to_allocvec(&state).unwrap();
        let back: PlantState = postcard::from_bytes(&bytes).unwrap();
        let bits = |s: &PlantState| -> Vec<u64> {
            s.position
                .iter()
                .chain(&s.velocity)
                .chain([&s.last.transmission, &s.last.transmission_ideal, &s.drive])
                .map(|x| x.to_bits())
                .collect()
        };
        assert_eq!(bits(&back), bits(&state));
        assert_eq!(back.escaped, state.escaped);
        assert_eq!(back.rng, state.rng);
        // Truncated input is an error, not a partial state.
        assert!(postcard::from_bytes::<PlantState>(&bytes[..bytes.len() - 1]).is_err());
    }

    #[test]
    fn bad_states_are_rejected_and_leave_the_plant_unchanged() {
        let p = trapped(2);
        let mut plant = Plant::new(p, 0.3).unwrap();
        plant.step(0.3, 1e-6).unwrap();
        let good = plant.state();

        let mut s = good.clone();
        s.velocity[1] = f64::NAN;
        assert!(matches!(
            plant.set_state(&s),
            Err(StateError::NotFinite { name: "vy", .. })
        ));
        let mut s = good.clone();
        s.drive = -1.0;
        assert!(
            matches!(plant.set_state(&s), Err(StateError::Parameter(ref e)) if e.name == "drive")
        );
        let mut s = good.clone();
        // The all-zero generator (four zero varints), which no seed reaches.
        s.rng = postcard::from_bytes(&[0, 0, 0, 0]).unwrap();
        assert!(generator::is_degenerate(&s.rng));
        assert_eq!(plant.set_state(&s), Err(StateError::DegenerateGenerator));
        assert!(s.rng != good.rng);
        assert_eq!(plant.state(), good);
    }

    #[test]
    fn parameters_round_trip_through_postcard() {
        for p in [
            PlantParameters::default(),
            PlantParameters::default().two_d(),
            PlantParameters {
                cavity: crate::Parameters {
                    fock_states: Some(9),
                    ..crate::Parameters::default()
                },
                motion: MotionMode::Frozen,
                ..trapped(u64::MAX)
            },
        ] {
            let bytes = postcard::to_allocvec(&p).unwrap();
            assert_eq!(postcard::from_bytes::<PlantParameters>(&bytes).unwrap(), p);
        }
    }
}
