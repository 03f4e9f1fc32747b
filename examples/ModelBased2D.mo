// Issue 13, beyond the paper: section IV.E's 2D motion (x held at an antinode), levels
// exhi/hi, switched by the asymmetric hysteresis on rho_dot from the model-based Kalman
// filter (the equation of motion in the model's own potential, observing T with
// its heterodyne noise). M' compares the windows 15-215 us and 1015-1215 us after the
// trigger; the controller's rho_dot_est (the paper's estimator) is still what M measures.
// The switching signal is the filter's rho_dot forecast 15 us ahead (rho_dot + rho_ddot *
// 15 us), on a symmetric band (delta = 0): in 2D, chosen on seeds 1-2000 from leads 10 and
// 15 us and bands lim = 0.02-0.07 m/s with delta = 0 or 0.03, and checked on seeds
// 2001-4000 (in-process loop): mean dwell 2.18 ms against 1.95 ms for lead 10 us with the
// paper's delta = 0.03 m/s.
model ModelBased2D "Issue 13: 2D motion, model-based Kalman filter between exhi and hi"
  parameter Integer seed = 1 "the plant's random stream: one atom drop per seed";
  parameter Real n_exlo = 0.05 "drive before the trigger (photons in the empty cavity)";
  AtomCavity plant(
    motion = Motion.two_d,
    max_substep = 1e-6 / 30,
    seed = seed,
    drive = n_exlo) "the atom in the cavity; drive starts at exlo";
  FeedbackController controller(
    strategy = Strategy.model_based,
    n_exlo = n_exlo,
    level_high = Level.exhi,
    level_low = Level.hi,
    detection_efficiency = 0.3,
    estimator_lead = 15e-6,
    delta = 0) "Kalman filter and hysteresis switching, 15 us forecast";
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive);
  annotation(experiment(StartTime = 0, StopTime = 30e-3, Interval = 1e-6));
end ModelBased2D;
