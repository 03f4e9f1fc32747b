"""`composer export-ssp` run by fmpy's SSP master (fmpy.ssp.simulate_ssp) against
`composer run --jacobi` of the same system, every difference explained and bounded.

fmpy's SSP master (fmpy/ssp/simulation.py), documented by its code:
1. it couples by Jacobi: every component steps on the values of the previous
   communication point, then the connections are applied; hence `--jacobi` here;
2. it starts every connector at 0.0, so in its first step every input is 0, where the
   composer's Jacobi master uses the outputs at the start time;
3. it applies the SSD's parameter bindings only when they are passed as its
   `parameter_set` (built here from the bindings fmpy itself read, with enumerations and
   Booleans as the numbers its set_value expects);
4. its row k carries time t_k and the outputs after the step from t_k, the composer's row
   k + 1 (time t_{k+1}) the same outputs.

The system: FrozenAtom (the atom held still, the controller in the loop). The plant's
transmission then depends only on the drive in force and the shot noise, whose random
stream is the same. The one difference of semantics (2) is the plant's first step at
drive 0 instead of exlo: the first transmission sample differs, and the controller's RC
filters carry that difference, decaying by (1 − α) a sample. So: the plant's outputs
are equal in every row after the first; the filtered transmission's difference is
bounded by |ΔT_1|·(1 − α)^(k−1); the trigger happens at the same sample; the drive
sequence is the same.
"""

import math
import subprocess

import numpy as np
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd

from project_helpers import csv_dicts


class _Parameter:
    def __init__(self, name, value):
        self.name, self.value = name, value


class _ParameterSet:
    def __init__(self, parameters):
        self.parameters = parameters


def parameter_set(ssp, fmu_dir):
    """The SSD's component bindings as fmpy's simulate_ssp takes them: `component.name`,
    enumerations by their integer value, Booleans as 1/0."""
    ssd = read_ssd(str(ssp))
    params = []
    for element in ssd.system.elements:
        md = read_model_description(str(fmu_dir / (element.source.split("/")[-1])))
        types = {t.name: t for t in md.typeDefinitions}
        variables = {v.name: v for v in md.modelVariables}
        for binding in element.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    v = variables[p.name]
                    value = p.value
                    if p.type == "Enumeration":
                        items = types[v.declaredType.name].items
                        value = next(int(i.value) for i in items if i.name == value)
                    elif p.type == "Boolean":
                        value = 1.0 if value in ("true", "1") else 0.0
                    params.append(_Parameter(f"{element.name}.{p.name}", value))
    return _ParameterSet(params)


def test_fmpy_runs_the_exported_ssp_as_the_jacobi_composer(
        project_root, fmu_dir, composer_bin, tmp_path):
    system = project_root / "examples" / "FrozenAtom.mo"
    ssp = tmp_path / "FrozenAtom.ssp"
    subprocess.run([str(composer_bin), "export-ssp", str(system), "-o", str(ssp)], check=True,
                   capture_output=True)
    out = tmp_path / "jacobi.csv"
    subprocess.run([str(composer_bin), "run", str(ssp), "--jacobi", "--out", str(out)],
                   check=True, capture_output=True)
    ours = csv_dicts(out)
    stop, h = 1e-3, 1e-6
    result = simulate_ssp(str(ssp), stop_time=stop, step_size=h,
                          parameter_set=parameter_set(ssp, fmu_dir))
    n = min(len(result), len(ours) - 1)
    assert n >= 990, (len(result), len(ours))
    ours = ours[1:n + 1]   # row k + 1 of the composer is row k of fmpy (4.)
    fm = result[:n]

    def col(name, rows=ours):
        return np.array([float(r[name]) if r[name] not in ("true", "false") else
                         float(r[name] == "true") for r in rows])

    # The plant: equal in every row but the first (its first step at drive 0 in fmpy).
    for name in ["plant.transmission", "plant.rho", "plant.coupling", "plant.excited"]:
        a, b = col(name), fm[name].astype(float)
        assert a[0] != b[0] or name in ("plant.rho", "plant.coupling"), name
        np.testing.assert_array_equal(a[1:], b[1:], err_msg=name)
    # The drive: fmpy's row 0 is the controller's first output (after its zero inputs),
    # and then the same sequence, trigger included.
    np.testing.assert_array_equal(col("controller.drive")[1:], fm["controller.drive"][1:])
    trig_ours = np.argmax(col("controller.triggered") > 0)
    trig_fmpy = np.argmax(fm["controller.triggered"].astype(float) > 0)
    assert trig_ours == trig_fmpy and trig_ours > 0
    # The filtered transmission: the first sample's difference, decaying as the RC
    # filter forgets it, (1 - alpha) a sample, alpha = 1 - exp(-2 pi f_c dt).
    alpha = -math.expm1(-2 * math.pi * 1e5 * h)
    d = np.abs(col("controller.transmission_filtered") - fm["controller.transmission_filtered"])
    d0 = d[1]
    assert d0 > 0
    print(f"first-sample difference {d0:.3e}, trigger at row {trig_ours}, rows {n}")
    bound = d0 * (1 - alpha) ** (np.arange(n) - 1) * (1 + 1e-9) + 1e-15
    assert np.all(d[1:] <= bound[1:]), np.max(d[1:] / bound[1:])
    assert d[200] < 1e-12 * max(abs(col("controller.transmission_filtered")[200]), 1e-3)
