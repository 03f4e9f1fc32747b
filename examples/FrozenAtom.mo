/* An atom held still at a distance rho0 from the cavity axis, at an antinode (x = 0):
   transmission, forces and shot noise are live, the position is not. The controller
   runs as in the experiment, so its estimate rho_est can be read against the true
   rho = rho0. */
model FrozenAtom "an atom frozen at rho0 from the axis, with the controller in the loop"
  parameter Real rho0 = 5e-6 "distance from the cavity axis [m]";
  parameter Real n_exlo = 0.05 "drive before the trigger (photons in the empty cavity)";
  AtomCavity plant(
    motion = Motion.frozen,
    drop = false,
    x0 = 0,
    y0 = rho0,
    z0 = 0,
    drive = n_exlo) "the atom, held at (0, rho0, 0)";
  FeedbackController controller(
    strategy = Strategy.'constant',
    constant_level = Level.hi,
    n_exlo = n_exlo) "estimator; the drive goes to hi at the trigger";
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive);
  connect(plant.drive_reference_code, controller.plant_drive_reference);
  annotation(experiment(StartTime = 0, StopTime = 1e-3, Interval = 1e-6));
end FrozenAtom;
