// Perfect sensing (Lynn, Birnbaum & Kimble 2005, section IV.A and Fig. 6): the naive
// hysteresis applied to the true rho_dot of the plant, through a 10 us box filter,
// instead of the estimate from the transmission.
// The drive levels count photons in the empty cavity at the probe frequency
// (drive_reference = probe on both FMUs), with that reading's trigger threshold and drop
// aperture: the reading under which the reproduction finds the paper's results
// (docs/reproduction/README.md; the README's "What a drive level counts").
model PerfectSensing3D "Fig. 6: 3D motion, hysteresis on the true rho_dot"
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
    strategy = Strategy.perfect_sensing,
    n_exlo = n_exlo,
    level_high = Level.hi,
    level_low = Level.lo,
    box_filter = 10e-6,
    lim = 0.05,
    delta = 0.03) "estimator and switching strategy";
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive);
  connect(plant.drive_reference_code, controller.plant_drive_reference);
  annotation(experiment(StartTime = 0, StopTime = 5e-3, Interval = 1e-6));
end PerfectSensing3D;
