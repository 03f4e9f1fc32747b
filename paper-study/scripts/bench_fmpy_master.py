#!/usr/bin/env python3
"""Times fmpy's low-level API against `composer run` driving the same system, in one
script, and prints the ratio per FMU per communication step.

    .venv/bin/python paper-study/scripts/bench_fmpy_master.py [--n 4] [--fmpy-steps 20000]
        [--composer-steps 1000000] [--reps 3] [--composer BIN] [--fmu-dir DIR]

Needs `cargo xtask fmu` (target/fmu/Fmi2Example.fmu) and `cargo build --release -p
composer` first. A benchmark, not a test: the ratio moves with the machine's load, so it
is printed, never asserted.

The system: N Fmi2Example FMUs (k = 1, x0 = 1) in a ring, x of one into u of the next,
stepped at 1 us with Gauss-Seidel in the declared order (what `composer run` does).

* fmpy: one FMU2Slave per component, all instantiated and initialised before the clock
  starts; per step and component one getReal of the source's x, one setReal of u and one
  doStep, and x of the first component kept in a list (the one recorded column). Only the
  stepping loop is timed, so fmpy is not charged for extraction or instantiation.
* composer: `composer run` on the same system written to a temporary folder, recording
  the same column to a CSV file. Its process start-up, FMU extraction, loading and
  instantiation are subtracted: the time of a 1-step run of the same file is taken off
  the long run's, and the difference is divided by the steps that remain.

Before timing, a `composer run` of --fmpy-steps steps is compared with fmpy's column:
equal bit for bit, so both drove the same system.
"""

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[2]
FMU = ROOT / "target" / "fmu" / "Fmi2Example.fmu"
COMPOSER = ROOT / "target" / "release" / "composer"
H = 1e-6


def ring_source(n, stop_steps):
    lines = [f'model Ring{n} "{n} example FMUs in a ring"']
    lines += [f"  Fmi2Example c{i}(k = 1, x0 = 1);" for i in range(n)]
    lines.append("equation")
    lines += [f"  connect(c{i}.x, c{(i + 1) % n}.u);" for i in range(n)]
    lines.append(f"  annotation(experiment(StartTime = 0, StopTime = {stop_steps}e-6, "
                 "Interval = 1e-6));")
    lines.append(f"end Ring{n};")
    return "\n".join(lines) + "\n"


class FmpyRing:
    """The ring through fmpy's FMU2Slave, instantiated and initialised."""

    def __init__(self, n, unzipdir, md):
        vr = {v.name: v.valueReference for v in md.modelVariables}
        self.x, self.u = vr["x"], vr["u"]
        self.slaves = []
        for i in range(n):
            s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                          modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=f"c{i}")
            s.instantiate()
            s.setReal([vr["k"], vr["x0"]], [1.0, 1.0])
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
            self.slaves.append(s)
        self.n_done = 0

    def run(self, steps):
        """Steps on from where the last run ended; returns (seconds, column of c0.x)."""
        slaves, x, u = self.slaves, [self.x], [self.u]
        pairs = [(s, slaves[i - 1]) for i, s in enumerate(slaves)]
        column = []
        first = self.n_done
        start = time.perf_counter()
        for k in range(first, first + steps):
            t = k * H
            for s, source in pairs:
                s.setReal(u, source.getReal(x))
                s.doStep(t, H)
            column.append(slaves[0].getReal(x)[0])
        seconds = time.perf_counter() - start
        self.n_done += steps
        return seconds, column

    def close(self):
        for s in self.slaves:
            s.terminate()
            s.freeInstance()


def composer_run(mo, csv_path, stop_steps):
    """Wall time of one `composer run` of `mo` to `stop_steps` steps."""
    cmd = [str(COMPOSER), "run", str(mo), "--fmu-path", str(FMU.parent),
           "--stop-time", f"{stop_steps}e-6", "--record", "c0.x", "--out", str(csv_path)]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def read_column(csv_path):
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time", "c0.x"], rows[0]
    return [float(r[1]) for r in rows[1:]]


def main():
    global COMPOSER, FMU
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=4, help="FMUs in the ring")
    ap.add_argument("--fmpy-steps", type=int, default=20_000)
    ap.add_argument("--composer-steps", type=int, default=1_000_000)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--composer", type=Path, default=COMPOSER,
                    help="the composer binary (default target/release/composer)")
    ap.add_argument("--fmu-dir", type=Path, default=FMU.parent,
                    help="the folder of Fmi2Example.fmu (default target/fmu)")
    a = ap.parse_args()
    COMPOSER, FMU = a.composer, a.fmu_dir / "Fmi2Example.fmu"
    for p, fix in [(FMU, "cargo xtask fmu"), (COMPOSER, "cargo build --release -p composer")]:
        if not p.exists():
            sys.exit(f"error: {p} is missing: run `{fix}` first")

    md = read_model_description(str(FMU))
    unzipdir = extract(str(FMU))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        mo = tmp / f"Ring{a.n}.mo"
        mo.write_text(ring_source(a.n, a.composer_steps))
        out = tmp / "ring.csv"

        # The same system: composer's column equals fmpy's bit for bit.
        check = FmpyRing(a.n, unzipdir, md)
        _, column = check.run(a.fmpy_steps)
        check.close()
        composer_run(mo, out, a.fmpy_steps)
        got = read_column(out)
        assert got[1:] == column, "composer run and fmpy disagree"
        print(f"ring of {a.n} Fmi2Example FMUs: composer run and fmpy agree bit for bit "
              f"over {a.fmpy_steps} steps")

        fmpy_ns, composer_ns, ratios = [], [], []
        for _ in range(a.reps):
            ring = FmpyRing(a.n, unzipdir, md)
            seconds, _ = ring.run(a.fmpy_steps)
            ring.close()
            f = seconds / (a.n * a.fmpy_steps)
            short = composer_run(mo, out, 1)
            long = composer_run(mo, out, a.composer_steps)
            c = (long - short) / (a.n * (a.composer_steps - 1))
            fmpy_ns.append(f * 1e9)
            composer_ns.append(c * 1e9)
            ratios.append(f / c)
    med = statistics.median
    print(f"fmpy FMU2Slave (getReal, setReal, doStep): {med(fmpy_ns):8.0f} ns per FMU per step "
          f"({a.fmpy_steps} steps)")
    print(f"composer run (CSV of c0.x, start-up taken off): {med(composer_ns):8.1f} ns per FMU "
          f"per step ({a.composer_steps} steps; 1-step run {short * 1e3:.0f} ms)")
    print(f"composer is {med(ratios):.0f}x faster (median of {a.reps}; goal >= 100x)")


if __name__ == "__main__":
    main()
