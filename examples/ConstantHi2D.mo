// Section IV.E of Lynn, Birnbaum & Kimble (2005): 2D motion, the drive held at hi
// after the trigger.
// The drive levels count photons in the empty cavity at the probe frequency
// (drive_reference = probe on both FMUs), with that reading's trigger threshold and drop
// aperture: the reading under which the reproduction finds the paper's results
// (docs/reproduction/README.md; the README's "What a drive level counts").
model ConstantHi2D "IV.E: 2D motion, constant hi"
  parameter Integer seed = 1 "the plant's random stream: one atom drop per seed";
  parameter Real n_exlo = 0.05 "drive before the trigger (photons in the empty cavity at the probe frequency)";
  AtomCavity plant(
    drive_reference = DriveReference.probe,
    drop_aperture = 75e-6,
    motion = Motion.two_d,
    max_substep = 1e-6 / 30,
    seed = seed,
    drive = n_exlo) "the atom in the cavity; drive starts at exlo";
  FeedbackController controller(
    drive_reference = DriveReference.probe,
    trigger_threshold = 0.2,
    strategy = Strategy.'constant',
    n_exlo = n_exlo,
    level_high = Level.exhi,
    level_low = Level.hi,
    constant_level = Level.hi) "estimator and switching strategy";
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive);
  connect(plant.drive_reference_code, controller.plant_drive_reference);
  annotation(experiment(StartTime = 0, StopTime = 30e-3, Interval = 1e-6));
end ConstantHi2D;
