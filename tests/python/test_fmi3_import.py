"""The composer's FMI 3.0 import: FMI 3.0 components in composer systems.

* `examples/WaitCycle3D_FMI3.mo` (both FMUs as FMI 3.0) writes the CSV of
  `examples/WaitCycle3D.mo` (FMI 2.0) byte for byte, three seeds; so does WaitCycle2D
  with its FMUs as FMI 3.0, and a system that mixes the standards (the plant FMI 3.0,
  the controller FMI 2.0);
* an FMI 3.0 FMU not written by this project (tests/foreign-fmus-fmi3/Oscillator3, C
  compiled at test time) runs in a composer system and gives, bit for bit, what fmpy's
  FMI 3.0 low-level loop gives at the same constant step, with each of its variable
  types (Float64, Int32, Boolean, an enumeration as Int64, String) and its parameters set
  from the system; its Float32 output is refused by name with the reason;
* the FMI 3.0 system exported as SSP runs from the archive to the same CSV, and exported
  as one FMU (a composite holding FMI 3.0 FMUs) runs in fmpy as composer runs it.
"""

import pathlib
import subprocess

import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402

from project_helpers import bits, csv_table  # noqa: E402

RECORD = [
    "plant.transmission", "plant.rho", "plant.rho_dot", "controller.drive",
    "controller.rho_est", "controller.triggered", "controller.switch_count",
    "controller.level",
]


def run(composer, system, out, *args):
    r = subprocess.run([str(composer), "run", str(system), "--out", str(out), *args],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r


def as_fmi3(text, fmi3_dir, plant=True, controller=True):
    """A system file's text with its plant and/or controller taken from `fmi3_dir` (by
    `__Composer(fmu = …)` after the component's description)."""
    for name, on in (("plant", plant), ("controller", controller)):
        if not on:
            continue
        fmu = fmi3_dir / ("AtomCavity.fmu" if name == "plant" else "FeedbackController.fmu")
        head, sep, rest = text.partition(f" {name}(")
        assert sep, f"no component {name}"
        opening = rest.index(') "') + 2
        closing = rest.index('"', opening + 1) + 1
        rest = (rest[:closing] + f'\n    annotation(__Composer(fmu = "{fmu}"))'
                + rest[closing:])
        text = head + sep + rest
    return text


@pytest.fixture(scope="module")
def built(composer_bin, plant_fmu, controller_fmu, fmu_dir):
    for n in ("AtomCavity", "FeedbackController"):
        assert (fmu_dir / "fmi3" / f"{n}.fmu").exists(), "run `cargo xtask fmu`"
    return composer_bin


@pytest.mark.parametrize("seed", [3, 7, 8])
def test_the_fmi3_example_writes_the_fmi2_csv(built, project_root, tmp_path, seed):
    fmi2, fmi3 = tmp_path / "fmi2.csv", tmp_path / "fmi3.csv"
    args = ["--set", f"seed={seed}", "--record", ",".join(RECORD)]
    run(built, project_root / "examples" / "WaitCycle3D.mo", fmi2, *args)
    r = run(built, project_root / "examples" / "WaitCycle3D_FMI3.mo", fmi3, *args)
    assert "ended the run" in r.stdout
    listing = subprocess.run([str(built), "list", str(project_root / "examples" / "WaitCycle3D_FMI3.mo")],
                             capture_output=True, text=True, check=True).stdout
    assert listing.count("; FMI 3.0,") == 2, listing
    assert fmi3.read_bytes() == fmi2.read_bytes()


@pytest.mark.parametrize("plant, controller", [(True, True), (True, False), (False, True)],
                         ids=["both", "plant only", "controller only"])
def test_fmi3_and_mixed_2d_systems_write_the_fmi2_csv(
        built, project_root, fmu_dir, tmp_path, plant, controller):
    source = (project_root / "examples" / "WaitCycle2D.mo").read_text()
    system = tmp_path / "WaitCycle2D.mo"
    system.write_text(as_fmi3(source, fmu_dir / "fmi3", plant, controller))
    # Each component is of the standard asked for (else the comparison proves nothing).
    listing = subprocess.run([str(built), "list", str(system), "--fmu-path", str(fmu_dir)],
                             capture_output=True, text=True, check=True).stdout
    heads = {line.split(" : ")[0]: line for line in listing.splitlines() if " : " in line}
    for name, fmi3 in (("plant", plant), ("controller", controller)):
        assert ("; FMI 3.0," if fmi3 else "; FMI 2.0,") in heads[name], heads[name]
    for seed in (3, 4, 9):
        args = ["--set", f"seed={seed}", "--stop-time", "1.5e-3", "--record", ",".join(RECORD),
                "--fmu-path", str(fmu_dir)]
        out2, out3 = tmp_path / f"fmi2_{seed}.csv", tmp_path / f"fmi3_{seed}.csv"
        run(built, project_root / "examples" / "WaitCycle2D.mo", out2, *args)
        run(built, system, out3, *args)
        assert out3.read_bytes() == out2.read_bytes(), f"seed {seed}"


@pytest.fixture(scope="module")
def oscillator(foreign_fmi3_fmus):
    return foreign_fmi3_fmus["Oscillator3"]


SYSTEM = """model Drive "Oscillator3, a foreign FMI 3.0 FMU, with its parameters set"
  Oscillator3 osc(k = 2.5e6, c = 150, x0 = 2e-3, u = 40, integrator = Integrator.explicit,
                  label = "from the system");
  annotation(experiment(StartTime = 0, StopTime = 2e-3, Interval = 1e-5));
end Drive;
"""


def fmpy_loop(fmu, h, n):
    """fmpy's FMI 3.0 low-level loop at the constant step h: the same start values, the
    outputs after each step (and at the start)."""
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="osc")
    f.instantiate()
    f.setFloat64([vr["k"], vr["c"], vr["x0"], vr["u"]], [2.5e6, 150.0, 2e-3, 40.0])
    f.setInt64([vr["integrator"]], [2])
    f.setString([vr["label"]], ["from the system"])
    f.enterInitializationMode(startTime=0.0, stopTime=n * h)
    f.exitInitializationMode()

    def row(t):
        x, v = f.getFloat64([vr["x"], vr["v"]])
        return [t, x, v, f.getInt32([vr["steps"]])[0], int(f.getBoolean([vr["right"]])[0]),
                f.getInt64([vr["integrator"]])[0], f.getString([vr["label"]])[0]]

    rows = [row(0.0)]
    for i in range(n):
        f.doStep(currentCommunicationPoint=i * h, communicationStepSize=h)
        rows.append(row((i + 1) * h))
    f.terminate()
    f.freeInstance()
    return rows


def test_a_foreign_fmi3_fmu_agrees_with_fmpys_loop(built, oscillator, tmp_path):
    system = pathlib.Path(oscillator).parent / "Drive.mo"
    system.write_text(SYSTEM)
    out = tmp_path / "drive.csv"
    record = "osc.x,osc.v,osc.steps,osc.right,osc.integrator,osc.label"
    run(built, system, out, "--record", record)
    header, rows = csv_table(out)
    assert header == ["time"] + record.split(",")
    theirs = fmpy_loop(oscillator, 1e-5, 200)
    assert len(rows) == len(theirs) == 201
    for mine, ref in zip(rows, theirs):
        for a, b in zip(mine[:3], ref[:3]):
            assert bits(a) == bits(b), (mine, ref)
        assert [int(mine[3]), int(mine[4]), int(mine[5])] == ref[3:6], (mine, ref)
        assert mine[6].strip('"') == ref[6]
    # The oscillator moved, on both sides of 0 (the Boolean changed).
    assert {r[4] for r in theirs} == {0, 1}


def test_an_unserved_fmi3_type_is_refused_by_name(built, oscillator, tmp_path):
    system = pathlib.Path(oscillator).parent / "Drive.mo"
    system.write_text(SYSTEM)
    r = subprocess.run([str(built), "run", str(system), "--out", str(tmp_path / "x.csv"),
                        "--record", "osc.x_single"], capture_output=True, text=True)
    assert r.returncode != 0
    assert "`x_single` is an FMI 3.0 Float32 variable" in r.stderr, r.stderr


def test_the_fmi3_system_as_ssp_runs_to_the_same_csv(built, project_root, tmp_path):
    ssp = tmp_path / "WaitCycle3D_FMI3.ssp"
    r = subprocess.run([str(built), "export-ssp", str(project_root / "examples" / "WaitCycle3D_FMI3.mo"),
                        "-o", str(ssp)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    args = ["--set", "plant.seed=8", "--record", ",".join(RECORD)]
    run(built, project_root / "examples" / "WaitCycle3D_FMI3.mo", tmp_path / "mo.csv", *args)
    run(built, ssp, tmp_path / "ssp.csv", *args)
    assert (tmp_path / "ssp.csv").read_bytes() == (tmp_path / "mo.csv").read_bytes()


def test_a_composite_of_fmi3_fmus_runs_in_fmpy_as_composer_runs_it(built, project_root, tmp_path):
    from fmpy import simulate_fmu

    system = project_root / "examples" / "WaitCycle3D_FMI3.mo"
    fmu = tmp_path / "c3.fmu"
    r = subprocess.run([str(built), "export-fmu", str(system), "-o", str(fmu), "--set", "seed=8"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    run(built, system, tmp_path / "c3.csv", "--set", "seed=8", "--record", "plant.rho,controller.drive")
    header, rows = csv_table(tmp_path / "c3.csv")
    result = simulate_fmu(str(fmu), stop_time=5e-3, output_interval=1e-6,
                          output=["plant.rho", "controller.drive"])
    assert len(result) == len(rows)
    for name in ("plant.rho", "controller.drive"):
        i = header.index(name)
        assert [bits(float(x)) for x in result[name]] == [bits(r[i]) for r in rows], name


def test_composer_list_names_the_standard_and_its_types(built, project_root):
    r = subprocess.run([str(built), "list", str(project_root / "examples" / "WaitCycle3D_FMI3.mo")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    head = r.stdout.splitlines()[0]
    assert head.startswith("plant : AtomCavity (") and "; FMI 3.0, modelIdentifier" in head, head
    g0 = next(l for l in r.stdout.splitlines() if l.strip().startswith("g0 "))
    assert "Float64" in g0 and "Real" not in g0, g0
    seed = next(l for l in r.stdout.splitlines() if l.strip().startswith("seed "))
    assert "Int32" in seed, seed
