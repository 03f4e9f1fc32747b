"""The coefficient tables AtomCavity and FeedbackController ship in resources/tables:
present, of this build, read instead of built (a table store folder named by
CAVITY_QED_TABLE_CACHE receives every table a run builds, so a run that builds none
leaves it empty), and without effect on the results."""

import os
import shutil
import subprocess
import sys
import zipfile

import pytest

CHILD = r"""
import math, sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
unzipped, name = sys.argv[1], sys.argv[2]
md = read_model_description(unzipped)
vr = {v.name: v.valueReference for v in md.modelVariables}
fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
fmu.instantiate()
fmu.setupExperiment(startTime=0.0)
rows = []
if name == "plant":
    fmu.setBoolean([vr["drop"]], [False])
    fmu.setInteger([vr["motion"]], [2])
    fmu.setReal([vr[n] for n in ("y0", "z0", "vy0", "vz0")], [3e-6, 2e-6, 0.03, -0.02])
    drive = lambda k: 0.325 + 0.275 * math.sin(2 * math.pi * k / 200)
    fmu.enterInitializationMode()
    fmu.setReal([vr["drive"]], [drive(0)])
    fmu.exitInitializationMode()
    for k in range(300):
        fmu.setReal([vr["drive"]], [drive(k)])
        fmu.doStep(currentCommunicationPoint=k * 1e-6, communicationStepSize=1e-6)
        rows.append(fmu.getReal([vr["rho"], vr["transmission"]]))
else:
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(50):
        fmu.setReal([vr["transmission"]], [0.01 * k])
        fmu.doStep(currentCommunicationPoint=k * 1e-6, communicationStepSize=1e-6)
        rows.append(fmu.getReal([vr["rho_est"]]))
fmu.freeInstance()
print("ROWS", repr(rows))
"""


def run(unzipped, name, store):
    env = dict(os.environ, CAVITY_QED_TABLE_CACHE=str(store))
    r = subprocess.run([sys.executable, "-c", CHILD, str(unzipped), name], env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    line = [l for l in r.stdout.splitlines() if l.startswith("ROWS ")][-1]
    return line[5:], sorted(os.listdir(store)) if store.exists() else []


@pytest.mark.parametrize("name,fixture", [("plant", "plant_fmu"), ("controller", "controller_fmu")])
def test_the_shipped_tables_are_read_not_built_and_change_nothing(name, fixture, request, tmp_path):
    fmu = request.getfixturevalue(fixture)
    with zipfile.ZipFile(fmu) as z:
        shipped = [n for n in z.namelist() if n.startswith("resources/tables/")]
        z.extractall(tmp_path / "shipped")
    assert len(shipped) >= 20, shipped
    assert all(n.endswith(".table") for n in shipped)
    bare = tmp_path / "bare"
    shutil.copytree(tmp_path / "shipped", bare)
    shutil.rmtree(bare / "resources" / "tables")

    rows_shipped, built_shipped = run(tmp_path / "shipped", name, tmp_path / "store-shipped")
    rows_bare, built_bare = run(bare, name, tmp_path / "store-bare")
    # With the shipped tables nothing is built (the store receives nothing); without them
    # the run builds its tables, the same files by name (the same build, the same keys).
    assert built_shipped == [], built_shipped
    assert built_bare, "a run without shipped tables built none"
    assert set(built_bare) <= {os.path.basename(n) for n in shipped}
    assert rows_shipped == rows_bare


def test_an_example_fmu_ships_no_tables(example_fmu):
    with zipfile.ZipFile(example_fmu) as z:
        assert not [n for n in z.namelist() if n.startswith("resources/")]
