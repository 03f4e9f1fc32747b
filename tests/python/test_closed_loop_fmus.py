"""The two FMUs coupled by fmpy reproduce the in-process closed loop bit for bit.

An independent master written here with fmpy's low-level API steps AtomCavity.fmu and
FeedbackController.fmu with 1 us communication steps, in the order the `composer`
documents:

1. the plant steps over [t_k, t_k+1] with the drive the controller chose;
2. the controller takes the plant's detected transmission (and its true rho, rho_dot)
   and steps over [t_k, t_k+1]: that is its sample at t_k+1, and it chooses the next
   drive. Both clocks start at the experiment's start time (the natural Gauss-Seidel
   master a user writes from the README).

For several seeds, the trigger time, the escape time and the number of switches after
the trigger must equal, exactly, what `composer ensemble --records` computes in
process. This proves the FMU adapters carry the models unchanged through FMI.
"""

import csv
import subprocess

import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import fmi2LastSuccessfulTime  # noqa: E402

from fmi_helpers import Instance, stepped  # noqa: E402

DT = 1e-6
SEEDS = range(1, 13)
MAX_STEPS = 5000  # composer's default max_time of 5 ms


@pytest.fixture(scope="module")
def fmus(fmu_dir, tmp_path_factory):
    out = {}
    for name in ("AtomCavity", "FeedbackController"):
        path = str(fmu_dir / f"{name}.fmu")
        md = read_model_description(path)
        out[name] = (md, extract(path, unzipdir=str(tmp_path_factory.mktemp(name))),
                     {v.name: v.valueReference for v in md.modelVariables})
    return out


@pytest.fixture(scope="module")
def reference(project_root, tmp_path_factory):
    records = tmp_path_factory.mktemp("composer") / "records.csv"
    subprocess.run(
        [str(project_root / "target" / "release" / "composer"), "ensemble", "--drops", str(len(SEEDS)),
         "--seed", str(SEEDS[0]), "--threads", "2", "--records", str(records)],
        check=True, capture_output=True, text=True,
    )
    with open(records) as f:
        return {int(r["seed"]): r for r in csv.DictReader(f)}


def run_drop(fmus, seed):
    pmd, pdir, pvr = fmus["AtomCavity"]
    cmd, cdir, cvr = fmus["FeedbackController"]
    with Instance(pmd, pdir, name=f"plant{seed}") as plant, Instance(cmd, cdir, name=f"ctrl{seed}") as ctrl:
        p, c = plant.fmu, ctrl.fmu
        p.setInteger([pvr["seed"]], [seed])
        p.setReal([pvr["drive"]], [0.05])
        plant.init(0.0)
        ctrl.init(0.0)
        drive = c.getReal([cvr["drive"]])[0]
        trigger, escape, switches_at_trigger, switches = None, None, 0, 0
        for k in range(MAX_STEPS):
            p.setReal([pvr["drive"]], [drive])
            if not stepped(p, k * DT, DT):
                escape = p.getRealStatus(fmi2LastSuccessfulTime)
                break
            t_meas, rho, rho_dot = p.getReal([pvr["transmission"], pvr["rho"], pvr["rho_dot"]])
            c.setReal([cvr["transmission"], cvr["rho_true"], cvr["rho_dot_true"]], [t_meas, rho, rho_dot])
            c.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
            drive, trigger_time = c.getReal([cvr["drive"], cvr["trigger_time"]])
            (triggered,) = c.getBoolean([cvr["triggered"]])
            (count,) = c.getInteger([cvr["switch_count"]])
            if triggered and trigger is None:
                trigger, switches_at_trigger = trigger_time, count
            if trigger is not None:
                switches = count - switches_at_trigger
        return trigger, escape, switches


def parse(x):
    return float(x) if x != "" else None


def test_fmus_coupled_by_fmpy_reproduce_the_in_process_loop(fmus, reference):
    triggered = 0
    for seed in SEEDS:
        trigger, escape, switches = run_drop(fmus, seed)
        ref = reference[seed]
        assert trigger == parse(ref["trigger_time_s"]), f"seed {seed}: trigger"
        assert escape == parse(ref["escape_time_s"]), f"seed {seed}: escape"
        if trigger is not None:
            triggered += 1
            assert switches == int(ref["switches"]), f"seed {seed}: switches"
    assert triggered >= 2, f"only {triggered} of {len(SEEDS)} drops triggered: choose other seeds"
