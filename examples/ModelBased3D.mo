// Issue 13, beyond the paper: 3D motion, levels hi/lo, switched by the hysteresis on
// rho_dot from the model-based particle filter (256 particles; estimator_particles = 0
// runs the Kalman filter). The filter models the radial motion at an antinode; the axial
// motion (not in its model) modulates T and is covered only by the measurement noise.
// The switching signal is the filter's rho_dot forecast 15 us ahead, on a symmetric band
// (delta = 0), the setting chosen in 2D (see ModelBased2D).
// The drive levels count photons in the empty cavity at the probe frequency
// (drive_reference = probe on both FMUs), with that reading's trigger threshold and drop
// aperture: the reading under which the reproduction finds the paper's results
// (docs/reproduction/README.md; the README's "What a drive level counts").
model ModelBased3D "Issue 13: 3D motion, model-based particle filter between hi and lo"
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
    strategy = Strategy.model_based,
    n_exlo = n_exlo,
    level_high = Level.hi,
    level_low = Level.lo,
    detection_efficiency = 0.3,
    estimator_lead = 15e-6,
    estimator_particles = 256,
    delta = 0) "particle filter and hysteresis switching, 15 us forecast";
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive);
  connect(plant.drive_reference_code, controller.plant_drive_reference);
  annotation(experiment(StartTime = 0, StopTime = 5e-3, Interval = 1e-6));
end ModelBased3D;
