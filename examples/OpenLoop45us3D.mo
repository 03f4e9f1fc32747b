// Data sets O1/O2 of Lynn, Birnbaum & Kimble (2005), Table I: 3D motion, open loop.
// After the trigger the drive switches between hi and lo every 45 us, whatever the atom
// does.
// The drive levels count photons in the empty cavity at the probe frequency
// (drive_reference = probe on both FMUs), with that reading's trigger threshold and drop
// aperture: the reading under which the reproduction finds the paper's results
// (docs/reproduction/README.md; the README's "What a drive level counts").
model OpenLoop45us3D "O1/O2: 3D motion, open loop, switching every 45 us"
  parameter Integer seed = 1 "the plant's random stream: one atom drop per seed";
  parameter Real n_exlo = 0.05 "drive before the trigger (photons in the empty cavity at the probe frequency)";
  AtomCavity plant(
    drive_reference = DriveReference.probe,
    drop_aperture = 75e-6,
    motion = Motion.three_d,
    seed = seed,
    drive = n_exlo) "the atom in the cavity; drive starts at exlo";
  FeedbackController controller(
    drive_reference = DriveReference.probe,
    trigger_threshold = 0.2,
    strategy = Strategy.open_loop,
    n_exlo = n_exlo,
    level_high = Level.hi,
    level_low = Level.lo,
    open_loop_period = 45e-6) "estimator and switching strategy";
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive);
  connect(plant.drive_reference_code, controller.plant_drive_reference);
  annotation(experiment(StartTime = 0, StopTime = 5e-3, Interval = 1e-6));
end OpenLoop45us3D;
