// The plant alone: one atom drop at the weak exlo drive, which never traps it. The atom
// falls through the mode; the run ends when it escapes (fmi2Discard + fmi2Terminated).
model PlantOnly "one atom drop through the cavity at a constant drive"
  parameter Integer seed = 2 "the plant's random stream";
  AtomCavity plant(
    motion = Motion.three_d,
    seed = seed,
    drive = 0.05) "the atom in the cavity, driven at exlo throughout";
  annotation(experiment(StartTime = 0, StopTime = 2e-3, Interval = 1e-6));
end PlantOnly;
