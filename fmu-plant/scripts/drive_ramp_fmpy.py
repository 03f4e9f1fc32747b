"""AtomCavity.fmu through fmpy with the drive as a continuous input (README, "The drive
as a continuous input"): the issue's case, 40 steps of 1 us with the drive ramped by 0.001
per step, and 1000 steps at a fixed drive, each in this fresh process.

    cargo xtask fmu && .venv/bin/python fmu-plant/scripts/drive_ramp_fmpy.py

Each case runs on its own instance (an atom started near the axis, drop = false, friction
and diffusion off so that it stays trapped for the whole run); times are wall-clock
around the doStep loop only. The first ramp meets drives no run in this process has
met, so it includes building the coefficient tables they need; the second ramp covers
the same drive range with new values (ramp offset by 0.0005), so it shows the steady cost.
"""

import sys
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

FMU = Path(__file__).resolve().parents[2] / "target" / "fmu" / "AtomCavity.fmu"


def instance(unzipdir, md, drive):
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="plant",
    )
    fmu.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setBoolean([vr["drop"], vr["dissipation"]], [False, False])
    fmu.setReal(
        [vr[n] for n in ("x0", "y0", "z0", "vx0", "vy0", "vz0")],
        [40e-9, 3e-6, 2e-6, 0.01, 0.03, -0.02],
    )
    fmu.setReal([vr["drive"]], [drive])
    fmu.exitInitializationMode()
    return fmu, vr["drive"]


def run(unzipdir, md, drives):
    fmu, drive_vr = instance(unzipdir, md, drives[0])
    start = time.perf_counter()
    t = 0.0
    for d in drives:
        fmu.setReal([drive_vr], [d])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=1e-6)
        t += 1e-6
    elapsed = time.perf_counter() - start
    fmu.terminate()
    fmu.freeInstance()
    return elapsed


def main():
    md = read_model_description(str(FMU))
    unzipdir = extract(str(FMU))
    cases = [
        ("40 steps, drive 0.3 + 0.001 k (first in the process)", [0.3 + 0.001 * k for k in range(40)]),
        ("40 steps, drive 0.3005 + 0.001 k", [0.3005 + 0.001 * k for k in range(40)]),
        ("1000 steps, drive 0.3 fixed", [0.3] * 1000),
        ("1000 steps, drive 0.3005 + 1e-5 k", [0.3005 + 1e-5 * k for k in range(1000)]),
    ]
    for name, drives in cases:
        elapsed = run(unzipdir, md, drives)
        print(f"{name}: {elapsed:.3f} s ({elapsed / len(drives) * 1e6:.0f} us a step)")


if __name__ == "__main__":
    sys.exit(main())
