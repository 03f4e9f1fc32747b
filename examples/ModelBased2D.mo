// Issue 13, beyond the paper: section IV.E's 2D motion (x held at an antinode), levels
// exhi/hi, switched by the asymmetric hysteresis on rho_dot from the model-based Kalman
// filter (the equation of motion in the model's own potential, observing T with
// its heterodyne noise). M' compares the windows 15-215 us and 1015-1215 us after the
// trigger; the controller's rho_dot_est (the paper's estimator) is still what M measures.
// The switching signal is the filter's rho_dot forecast 10 us ahead (rho_dot + rho_ddot *
// 10 us): over 2000 2D drops it gave a mean dwell of 1.98 ms against 1.77 ms at 0.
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
    estimator_lead = 10e-6) "Kalman filter and hysteresis switching, 10 us forecast";
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive);
  annotation(experiment(StartTime = 0, StopTime = 30e-3, Interval = 1e-6));
end ModelBased2D;
