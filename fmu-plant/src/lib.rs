//! `AtomCavity.fmu`: the plant of [`cavity_qed::Plant`] behind the FMI 2.0 Co-Simulation
//! interface of `fmi2-export`, with the variables of [`model_description::atom_cavity`].
//!
//! This crate only adapts: parameters are collected from the variables, validated and
//! turned into a [`Plant`] at fmi2ExitInitializationMode; every fmi2DoStep is one
//! information sample with the `drive` input in force; an escape ends the run with
//! fmi2Discard and `fmi2Terminated` (the layer's [`StepOutcome::Terminated`]).

#![forbid(unsafe_code)]

use cavity_qed::{DropDistribution, MotionMode, Plant, PlantParameters, SampleOutcome};
use fmi2_export::state::{StateReader, StateWriter};
use fmi2_export::{InstanceContext, Logger, Model, ModelError, StepOutcome};
use model_description::atom_cavity::{
    self, Var, CAVITY, MOTION_FROZEN, MOTION_THREE_D, MOTION_TWO_D,
};
use model_description::cavity::cavity_from;
use model_description::ModelDescription;

/// Parameter values as the importer set them (the layer applies the table's start
/// values right after [`Model::new`]).
#[derive(Clone, Debug, Default)]
struct Settings {
    /// Values of [`REAL_PARAMETERS`], in that order.
    reals: [f64; REAL_PARAMETERS.len()],
    motion: i32,
    seed: i32,
    substeps: i32,
    table_intervals: i32,
    shot_noise: bool,
    drop: bool,
    dissipation: bool,
}

impl Settings {
    /// The slot of a Real parameter, if `var` is one.
    fn slot(var: Var) -> Option<usize> {
        REAL_PARAMETERS.iter().position(|&v| v == var)
    }

    fn real(&self, var: Var) -> f64 {
        Self::slot(var).map_or(f64::NAN, |i| self.reals[i])
    }

    /// The plant parameters these settings describe.
    fn plant_parameters(&self) -> Result<PlantParameters, ModelError> {
        let motion = match self.motion {
            MOTION_FROZEN => MotionMode::Frozen,
            MOTION_TWO_D => MotionMode::TwoD,
            MOTION_THREE_D => MotionMode::ThreeD,
            other => {
                return Err(ModelError::new(format!(
                    "motion = {other} is not one of frozen (1), two_d (2), three_d (3)"
                )))
            }
        };
        let mut cavity = cavity_from(&CAVITY, |v| self.real(v));
        cavity.mass = self.real(Var::Mass);
        let drop = self.drop.then(|| DropDistribution {
            mot_height: self.real(Var::DropMotHeight),
            temperature: self.real(Var::DropTemperature),
            start_height: self.real(Var::DropStartHeight),
            aperture: self.real(Var::DropAperture),
        });
        // TODO(FMU layer rewrite): the `substeps` variable is mapped onto max_substep as
        // substeps per 1 µs until the variable declarations are regenerated.
        if !(1..=1_000_000).contains(&self.substeps) {
            return Err(ModelError::new(format!(
                "substeps = {} is invalid: allowed 1..=1000000",
                self.substeps
            )));
        }
        Ok(PlantParameters {
            cavity,
            motion,
            max_substep: 1e-6 / self.substeps as f64,
            seed: self.seed.max(0) as u64,
            shot_noise: self.shot_noise,
            detection_efficiency: self.real(Var::DetectionEfficiency),
            gravity: self.real(Var::Gravity),
            cavity_length: self.real(Var::CavityLength),
            escape_radius: self.real(Var::EscapeRadius),
            drop,
            position: [self.real(Var::X0), self.real(Var::Y0), self.real(Var::Z0)],
            velocity: [
                self.real(Var::Vx0),
                self.real(Var::Vy0),
                self.real(Var::Vz0),
            ],
            table_intervals: self.table_intervals.max(0) as usize,
            dissipation: self.dissipation,
        })
    }
}

/// The Real parameters, in the order they are saved in an FMU state.
const REAL_PARAMETERS: [Var; 22] = [
    Var::G0,
    Var::Kappa,
    Var::Gamma,
    Var::DetuningCavity,
    Var::DetuningProbe,
    Var::Wavelength,
    Var::Waist,
    Var::Mass,
    Var::DetectionEfficiency,
    Var::X0,
    Var::Y0,
    Var::Z0,
    Var::Vx0,
    Var::Vy0,
    Var::Vz0,
    Var::DropMotHeight,
    Var::DropTemperature,
    Var::DropStartHeight,
    Var::DropAperture,
    Var::EscapeRadius,
    Var::CavityLength,
    Var::Gravity,
];

/// The AtomCavity FMU instance.
#[derive(Debug)]
pub struct AtomCavity {
    settings: Settings,
    /// The drive input [photons in the empty cavity on resonance].
    drive: f64,
    plant: Option<Plant>,
    fock_states: i32,
}

impl AtomCavity {
    fn plant(&self, var: Var) -> Result<&Plant, ModelError> {
        self.plant.as_ref().ok_or_else(|| {
            ModelError::new(format!(
                "{var:?} is computed at fmi2ExitInitializationMode; read it after initialization"
            ))
        })
    }
}

impl Model for AtomCavity {
    type Var = Var;

    fn model_description() -> ModelDescription {
        atom_cavity::model_description()
    }

    fn new(_ctx: &InstanceContext) -> Self {
        AtomCavity {
            settings: Settings::default(),
            drive: 0.0,
            plant: None,
            fock_states: 0,
        }
    }

    fn get_real(&self, var: Var) -> Result<f64, ModelError> {
        if let Some(i) = Settings::slot(var) {
            return Ok(self.settings.reals[i]);
        }
        if var == Var::Drive {
            return Ok(self.drive);
        }
        let p = self.plant(var)?;
        let [x, y, z] = p.position();
        let [vx, vy, vz] = p.velocity();
        let local = p.local();
        Ok(match var {
            Var::Transmission => p.sample().transmission,
            Var::TransmissionIdeal => p.sample().transmission_ideal,
            Var::X => x,
            Var::Y => y,
            Var::Z => z,
            Var::Rho => p.rho(),
            Var::RhoDot => p.rho_dot(),
            Var::Vx => vx,
            Var::Vy => vy,
            Var::Vz => vz,
            Var::Coupling => local.g / p.parameters().cavity.g0,
            Var::Excited => p.excited(),
            Var::ForceX => local.force[0],
            Var::ForceY => local.force[1],
            Var::ForceZ => local.force[2],
            Var::KineticEnergy => p.kinetic_energy(),
            Var::PotentialEnergy => p.potential_energy(),
            _ => return Err(ModelError::wrong_type(var, "Real")),
        })
    }

    fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
        if var == Var::Drive {
            self.drive = value;
            return Ok(());
        }
        let i = Settings::slot(var).ok_or_else(|| ModelError::wrong_type(var, "settable Real"))?;
        self.settings.reals[i] = value;
        Ok(())
    }

    fn get_integer(&self, var: Var) -> Result<i32, ModelError> {
        Ok(match var {
            Var::Motion => self.settings.motion,
            Var::Seed => self.settings.seed,
            Var::Substeps => self.settings.substeps,
            Var::TableIntervals => self.settings.table_intervals,
            Var::FockStates => {
                self.plant(var)?;
                self.fock_states
            }
            _ => return Err(ModelError::wrong_type(var, "Integer")),
        })
    }

    fn set_integer(&mut self, var: Var, value: i32) -> Result<(), ModelError> {
        match var {
            Var::Motion => self.settings.motion = value,
            Var::Seed => self.settings.seed = value,
            Var::Substeps => self.settings.substeps = value,
            Var::TableIntervals => self.settings.table_intervals = value,
            _ => return Err(ModelError::wrong_type(var, "settable Integer")),
        }
        Ok(())
    }

    fn get_boolean(&self, var: Var) -> Result<bool, ModelError> {
        match var {
            Var::ShotNoise => Ok(self.settings.shot_noise),
            Var::Drop => Ok(self.settings.drop),
            Var::Dissipation => Ok(self.settings.dissipation),
            Var::Escaped => Ok(self.plant(var)?.escaped()),
            _ => Err(ModelError::wrong_type(var, "Boolean")),
        }
    }

    fn set_boolean(&mut self, var: Var, value: bool) -> Result<(), ModelError> {
        match var {
            Var::ShotNoise => self.settings.shot_noise = value,
            Var::Drop => self.settings.drop = value,
            Var::Dissipation => self.settings.dissipation = value,
            _ => return Err(ModelError::wrong_type(var, "settable Boolean")),
        }
        Ok(())
    }

    fn setup(
        &mut self,
        _start_time: f64,
        _stop_time: Option<f64>,
        log: &Logger,
    ) -> Result<(), ModelError> {
        let params = self.settings.plant_parameters()?;
        let plant = Plant::new(params, self.drive).map_err(|e| {
            ModelError::new(format!("{e}; set it before fmi2ExitInitializationMode"))
        })?;
        self.fock_states = plant.table().fock().fock_states as i32;
        let [x, y, z] = plant.position();
        let [vx, vy, vz] = plant.velocity();
        log.event(&format!(
            "initialised: motion {:?}, substeps of at most {:e} s, seed {}, drive {} photons ({} Fock states), start r = ({x:.4e}, {y:.4e}, {z:.4e}) m, v = ({vx:.4e}, {vy:.4e}, {vz:.4e}) m/s{}",
            params.motion,
            params.max_substep,
            params.seed,
            self.drive,
            self.fock_states,
            if params.drop.is_some() { " (drawn from the drop distribution)" } else { "" }
        ));
        self.plant = Some(plant);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &Logger) -> Result<StepOutcome, ModelError> {
        let drive = self.drive;
        let plant = self
            .plant
            .as_mut()
            .ok_or_else(|| ModelError::new("fmi2DoStep before initialization"))?;
        match plant
            .step(drive, h)
            .map_err(|e| ModelError::new(e.to_string()))?
        {
            SampleOutcome::Continue => Ok(StepOutcome::Continue),
            SampleOutcome::Escaped { fraction } => {
                let at_time = t + fraction * h;
                let [x, y, z] = plant.position();
                log.event(&format!(
                    "the atom escaped at t = {at_time:.9e} s (r = ({x:.4e}, {y:.4e}, {z:.4e}) m, rho = {:.4e} m): the run ends",
                    plant.rho()
                ));
                Ok(StepOutcome::Terminated { at_time })
            }
        }
    }

    fn save_state(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        w.f64s(&self.settings.reals).f64(self.drive);
        let s = &self.settings;
        w.i32(s.motion)
            .i32(s.seed)
            .i32(s.substeps)
            .i32(s.table_intervals)
            .bool(s.shot_noise)
            .bool(s.drop)
            .bool(s.dissipation);
        w.i32(self.fock_states);
        match &self.plant {
            None => {
                w.bool(false);
            }
            Some(p) => {
                let bytes = postcard::to_allocvec(&p.state()).expect("a plant state encodes");
                w.bool(true).bytes(&bytes);
            }
        }
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let mut r = StateReader::new(bytes);
        let reals = r.f64s("Real parameters")?;
        self.settings.reals = reals.try_into().map_err(|v: Vec<f64>| {
            ModelError::new(format!(
                "FMU state: {} Real parameters, expected {}",
                v.len(),
                REAL_PARAMETERS.len()
            ))
        })?;
        self.drive = r.f64("drive")?;
        self.settings.motion = r.i32("motion")?;
        self.settings.seed = r.i32("seed")?;
        self.settings.substeps = r.i32("substeps")?;
        self.settings.table_intervals = r.i32("table_intervals")?;
        self.settings.shot_noise = r.bool("shot_noise")?;
        self.settings.drop = r.bool("drop")?;
        self.settings.dissipation = r.bool("dissipation")?;
        self.fock_states = r.i32("fock_states")?;
        self.plant = if r.bool("plant present")? {
            // A fresh plant with the saved parameters; its drop and drive are then
            // replaced by the saved motion, random stream and drive in force.
            let params = self.settings.plant_parameters()?;
            let state = postcard::from_bytes(r.bytes("plant state")?)
                .map_err(|e| ModelError::new(format!("FMU state: plant state: {e}")))?;
            let plant = Plant::from_state(params, &state)
                .map_err(|e| ModelError::new(format!("FMU state: {e}")))?;
            Some(plant)
        } else {
            None
        };
        r.finish()
    }
}

fmi2_export::export_fmu!(AtomCavity);
