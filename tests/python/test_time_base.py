"""The same answer whatever the host: fmpy's simulate_fmu, which passes each step as
(n+1)·h − t_n (varying in its last bits), and a low-level loop that passes a constant h
and adds it up give bit-identical plant outputs, because the FMU snaps step sizes to its
1 ns time base and steps its own clock (fmi2-export/src/time.rs).
"""

import numpy as np
import pytest

from fmpy import simulate_fmu
from fmi_helpers import Instance, set_value, stepped

H = 1e-6
OUTPUTS = ["transmission", "transmission_ideal", "x", "y", "z", "rho", "rho_dot",
           "vx", "vy", "vz", "coupling", "escaped"]
CASES = [
    # (start time, stop after, start values): an atom started near the axis, in 3D and
    # 2D, and a drop (which escapes early), from t = 0 and from t = 0.1 s.
    (0.0, 2e-3, {"drive": 0.3, "seed": 5, "drop": False, "y0": 2e-6}),
    (0.0, 2e-3, {"drive": 0.3, "seed": 11, "motion": 2, "drop": False, "y0": 3e-6}),
    (0.1, 1e-3, {"drive": 0.3, "seed": 7, "drop": False, "y0": 2e-6}),
    (0.0, 2e-3, {"drive": 0.3, "seed": 5}),
]


@pytest.fixture(scope="module")
def fmu(plant_fmu):
    """The FMU of conftest's md and unzipdir."""
    return plant_fmu


def constant_h_loop(md, unzipdir, t0, duration, start):
    """A host that passes a constant h and adds it up: the outputs after every step."""
    var = {v.name: v for v in md.modelVariables}
    rows = []
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        for name, value in start.items():
            set_value(f, var[name], value)
        inst.init(t0)
        vrs = [var[n].valueReference for n in OUTPUTS]
        reals = [var[n].valueReference for n in OUTPUTS if var[n].type == "Real"]
        t = t0
        steps = round(duration / H)
        for _ in range(steps):
            going = stepped(f, t, H)
            t += H
            values = dict(zip(reals, f.getReal(reals)))
            rows.append([values.get(vr, np.nan) for vr in vrs])
            if not going:
                break
    return np.array(rows)


def real_columns(md):
    var = {v.name: v for v in md.modelVariables}
    return [i for i, n in enumerate(OUTPUTS) if var[n].type == "Real"]


@pytest.mark.parametrize("t0,duration,start", CASES)
def test_fmpy_steps_and_constant_steps_give_identical_outputs(plant_fmu, md, unzipdir,
                                                              t0, duration, start):
    result = simulate_fmu(plant_fmu, start_time=t0, stop_time=t0 + duration,
                          output_interval=H, output=OUTPUTS, start_values=start)
    loop = constant_h_loop(md, unzipdir, t0, duration, start)
    # simulate_fmu's first row is the start; then one row per step, as the loop's.
    assert len(result) - 1 == len(loop), (len(result), len(loop))
    # fmpy's step sizes really do vary in their last bits over the run (else the test
    # is moot): how many of them are not h.
    n = np.arange(len(loop))
    fmpy_steps = (t0 + (n + 1) * H) - (t0 + n * H)
    assert np.count_nonzero(fmpy_steps != H) > len(loop) // 10
    for i in real_columns(md):
        name = OUTPUTS[i]
        ours = loop[:, i]
        theirs = np.asarray(result[name][1:], dtype=float)
        diff = np.flatnonzero(ours != theirs)
        assert diff.size == 0, (
            f"{name} differs first after step {diff[0] + 1}: fmpy {theirs[diff[0]]!r}, "
            f"constant h {ours[diff[0]]!r}")
