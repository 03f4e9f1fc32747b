// Issue 13, beyond the paper: section IV.E's 2D motion (x held at an antinode), levels
// exhi/hi, switched by the hysteresis on rho_dot from the model-based particle filter
// (256 particles moving in the model's own potential with its momentum diffusion, each
// weighed by the detector's exact likelihood of the measured T). M' compares the windows
// 15-215 us and 1015-1215 us after the trigger; the controller's rho_dot_est (the paper's
// estimator) is still what M measures. estimator_particles = 0 runs the extended Kalman
// filter instead (mean dwell over seeds 1-2000: Kalman 14.1 ms, 256 particles 13.1 ms,
// Welch p = 0.049, their standard errors 0.37 and 0.36 ms; docs/physics.md).
// The switching signal is the filter's rho_dot forecast 15 us ahead (rho_dot + rho_ddot *
// 15 us), on a symmetric band (delta = 0): chosen for the Kalman filter on seeds 1-2000
// from leads 10 and 15 us and bands lim = 0.02-0.07 m/s with delta = 0 or 0.03, checked on
// seeds 2001-4000 (in-process loop); for the particle filter leads 0 / 10 / 15 / 20 us
// and delta = 0.03 at 15 us gave 2.55 / 2.87 / 2.98 / 2.94 and 2.63 ms on seeds 1-2000.
// The drive levels count photons in the empty cavity at the probe frequency
// (drive_reference = probe on both FMUs), with that reading's trigger threshold and drop
// aperture: the reading under which the reproduction finds the paper's results
// (docs/reproduction/README.md; the README's "What a drive level counts").
model ModelBased2D "Issue 13: 2D motion, model-based particle filter between exhi and hi"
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
    strategy = Strategy.model_based,
    n_exlo = n_exlo,
    level_high = Level.exhi,
    level_low = Level.hi,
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
  annotation(experiment(StartTime = 0, StopTime = 30e-3, Interval = 1e-6));
end ModelBased2D;
