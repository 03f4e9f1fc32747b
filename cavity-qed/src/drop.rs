//! Atom drops: initial conditions of an atom released from the MOT above the cavity
//! (the paper, section II). Every draw comes from the plant's one seeded stream.

use crate::params::{ParameterError, K_B};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// The distribution of atoms arriving at the cavity. The paper does not state these
/// numbers; they are the model's free parameters (see the README on their calibration).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DropDistribution {
    /// Height of the MOT above the cavity axis H \[m\]: free fall from rest sets the mean
    /// vertical speed √(2 g (H − y_start)) at the start of the simulation.
    pub mot_height: f64,
    /// Temperature of the released atoms T \[K\]: each velocity component gets a thermal
    /// spread √(k_B T / m).
    pub temperature: f64,
    /// Height above the axis where the simulation starts y_start \[m\] (several waists,
    /// where the coupling is negligible).
    pub start_height: f64,
    /// Full width of the aperture in z that the mirror substrates leave open \[m\]; z is
    /// uniform over it.
    pub aperture: f64,
}

impl Default for DropDistribution {
    fn default() -> Self {
        Self {
            mot_height: 1.2e-3,
            temperature: 10e-6,
            start_height: 28e-6,
            aperture: 20e-6,
        }
    }
}

impl DropDistribution {
    /// Checks the distribution's own parameters.
    pub fn validate(&self) -> Result<(), ParameterError> {
        let err = |name: &'static str, value: f64, allowed: &str| {
            Err(ParameterError {
                name,
                value,
                allowed: allowed.to_string(),
            })
        };
        if !(self.start_height.is_finite() && self.start_height > 0.0) {
            return err("drop_start_height", self.start_height, "a finite value > 0");
        }
        if !(self.mot_height.is_finite() && self.mot_height > self.start_height) {
            return err(
                "drop_mot_height",
                self.mot_height,
                &format!("a finite value > drop_start_height = {}", self.start_height),
            );
        }
        if !(self.temperature.is_finite() && self.temperature >= 0.0) {
            return err("drop_temperature", self.temperature, "a finite value >= 0");
        }
        if !(self.aperture.is_finite() && self.aperture >= 0.0) {
            return err("drop_aperture", self.aperture, "a finite value >= 0");
        }
        Ok(())
    }

    /// Draws (position, velocity): x uniform over one standing-wave period [−λ/2, λ/2),
    /// y = start height, z uniform over the aperture; thermal velocities plus the fall.
    pub fn sample(
        &self,
        rng: &mut impl Rng,
        wavelength: f64,
        mass: f64,
        gravity: f64,
    ) -> ([f64; 3], [f64; 3]) {
        let x = wavelength * (rng.gen::<f64>() - 0.5);
        let z = self.aperture * (rng.gen::<f64>() - 0.5);
        let sigma_v = (K_B * self.temperature / mass).sqrt();
        let mut normal = || -> f64 { StandardNormal.sample(rng) };
        let fall = (2.0 * gravity * (self.mot_height - self.start_height)).sqrt();
        let v = [
            sigma_v * normal(),
            -fall + sigma_v * normal(),
            sigma_v * normal(),
        ];
        ([x, self.start_height, z], v)
    }
}
