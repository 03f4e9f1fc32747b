model Noise "a seeded Ornstein-Uhlenbeck process: the composer's ensembles on a model that is not the paper's"
  parameter Integer seed = 1 "the noise stream";
  parameter Real sigma = 2 "noise amplitude [1/sqrt(s)]";
  Fmi2Example ou(seed = seed, sigma = sigma, x0 = 1, u = 0);
  annotation(experiment(StartTime = 0, StopTime = 2e-3, Interval = 1e-5));
end Noise;
