"""How long a continuously driven AtomCavity takes to start, with the coefficient tables
the FMU ships (resources/tables) and without them (the same FMU with that folder
removed), each in a fresh process with no table store (CAVITY_QED_TABLE_CACHE unset).

Per run, fmpy's low-level FMU2Slave: instantiate a trapped atom (2D, no drop), initialise,
then 1 ms of 1 µs steps with
the drive a sine between 0.05 and 0.6 (period 200 µs, starting at 0.325, between two
drive nodes). Prints the time to the end of the first doStep and to the end of the 1 ms,
medians over --rounds alternating rounds, and the ratio.

    .venv/bin/python paper-study/scripts/bench_first_step.py [--fmu target/fmu/AtomCavity.fmu] [--rounds 3] [--probe]
"""

import argparse
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

CHILD = r"""
import math, sys, time
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
unzipped, reference = sys.argv[1], int(sys.argv[2])
t0 = time.perf_counter()
md = read_model_description(unzipped)
vr = {v.name: v.valueReference for v in md.modelVariables}
fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plant")
fmu.instantiate()
fmu.setupExperiment(startTime=0.0)
# A trapped atom in 2D, no drop (the start of `cargo bench -p cavity-qed --bench drive`).
fmu.setBoolean([vr["drop"]], [False])
fmu.setInteger([vr["motion"]], [2])  # Motion.two_d
fmu.setInteger([vr["drive_reference"]], [reference])
fmu.setReal([vr[n] for n in ("x0", "y0", "z0", "vx0", "vy0", "vz0")],
            [40e-9, 3e-6, 2e-6, 0.01, 0.03, -0.02])
drive = lambda k: 0.325 + 0.275 * math.sin(2 * math.pi * k / 200)
fmu.enterInitializationMode()
fmu.setReal([vr["drive"]], [drive(0)])
fmu.exitInitializationMode()
first = None
steps = 0
for k in range(1000):
    fmu.setReal([vr["drive"]], [drive(k)])
    try:
        fmu.doStep(currentCommunicationPoint=k * 1e-6, communicationStepSize=1e-6)
    except Exception:  # fmi2Discard: the atom escaped; the run ends there
        break
    steps += 1
    if first is None:
        first = time.perf_counter() - t0
total = time.perf_counter() - t0
fmu.freeInstance()
print('RESULT', first, total, steps)
"""


def run(unzipped, reference):
    env = {k: v for k, v in os.environ.items() if k != "CAVITY_QED_TABLE_CACHE"}
    r = subprocess.run([sys.executable, "-c", CHILD, unzipped, str(reference)], env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"the run in {unzipped} failed:\n{r.stderr}")
    out = [l for l in r.stdout.splitlines() if l.startswith("RESULT ")][-1].split()
    return float(out[1]), float(out[2]), int(out[3])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", default="target/fmu/AtomCavity.fmu")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--probe", action="store_true",
                    help="the drive counted at the probe frequency (drive_reference = probe)")
    a = ap.parse_args()
    from fmpy import extract
    with tempfile.TemporaryDirectory() as tmp:
        shipped = extract(a.fmu, os.path.join(tmp, "shipped"))
        bare = os.path.join(tmp, "bare")
        shutil.copytree(shipped, bare)
        tables = os.path.join(bare, "resources", "tables")
        n = len(os.listdir(tables))
        shutil.rmtree(tables)
        times = {"shipped": [], "bare": []}
        for _ in range(a.rounds):
            for name, d in (("shipped", shipped), ("bare", bare)):
                times[name].append(run(d, 2 if a.probe else 1))
    med = {k: (statistics.median(t[0] for t in v), statistics.median(t[1] for t in v))
           for k, v in times.items()}
    reading = "at the probe frequency" if a.probe else "on resonance"
    print(f"AtomCavity, sine drive 0.05..0.6 {reading}, fresh process each, medians of {a.rounds}:")
    steps = min(t[2] for v in times.values() for t in v)
    for name, label in (("shipped", f"with its {n} shipped tables"), ("bare", "without them")):
        f, t = med[name]
        print(f"  {label:28s} first doStep done {f:7.3f} s, the run done {t:7.3f} s")
    print(f"  ratio (without / with): first step {med['bare'][0] / med['shipped'][0]:.1f}x, "
          f"the run {med['bare'][1] / med['shipped'][1]:.1f}x ({steps} steps of 1 µs before "
          f"the atom escaped, at most 1000)")


if __name__ == "__main__":
    main()
