// WaitCycle3D.mo with both FMUs as FMI 3.0 Co-Simulation FMUs (target/fmu/fmi3/, written
// by `cargo xtask fmu`): the same system, and `composer run` writes the same CSV as for
// the FMI 2.0 system, byte for byte (tests/python/test_fmi3_import.py).
//
// Data sets C1/C2 of Lynn, Birnbaum & Kimble (2005), Table I: 3D motion, closed loop.
// Wait a cycle (section IV.C): one forced hi -> lo switch 45 us after the trigger, then
// each switch (previous cycle - 20 us) after a hysteresis crossing of the estimated
// rho_dot.
// The drive levels count photons in the empty cavity at the probe frequency
// (drive_reference = probe on both FMUs), with that reading's trigger threshold and drop
// aperture: the reading under which the reproduction finds the paper's results
// (docs/reproduction/README.md; the README's "What a drive level counts").
model WaitCycle3D_FMI3 "C1/C2: 3D motion, closed loop (wait a cycle)"
  parameter Integer seed = 1 "the plant's random stream: one atom drop per seed";
  parameter Real n_exlo = 0.05 "drive before the trigger (photons in the empty cavity at the probe frequency)";
  AtomCavity plant(
    drive_reference = DriveReference.probe,
    drop_aperture = 75e-6,
    motion = Motion.three_d,
    seed = seed,
    drive = n_exlo) "the atom in the cavity; drive starts at exlo"
    annotation(__Composer(fmu = "../target/fmu/fmi3/AtomCavity.fmu"));
  FeedbackController controller(
    drive_reference = DriveReference.probe,
    trigger_threshold = 0.2,
    strategy = Strategy.wait_cycle,
    n_exlo = n_exlo,
    level_high = Level.hi,
    level_low = Level.lo,
    initial_switch_delay = 45e-6,
    wait_offset = 20e-6) "estimator and switching strategy"
    annotation(__Composer(fmu = "../target/fmu/fmi3/FeedbackController.fmu"));
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive);
  connect(plant.drive_reference_code, controller.plant_drive_reference);
  annotation(experiment(StartTime = 0, StopTime = 5e-3, Interval = 1e-6));
end WaitCycle3D_FMI3;
