"""fmpy against the FMI 3.0 archives of the project's FMUs (`target/fmu/fmi3/`).

The FMI 3.0 archives hold the same binaries as the FMI 2.0 ones (each exports both
standards' functions) and the same variable table in FMI 3.0's elements. What an
independent FMI 3.0 importer sees:

* fmpy's `validate_fmu` (the FMI 3.0 XSD and its own checks) finds nothing;
* `simulate_fmu` of the FMI 3.0 plant gives the FMI 2.0 plant's result bit for bit
  (three seeds, 3D and 2D, runs that end when the atom escapes: FMI 3.0's
  `terminateSimulation` stops fmpy where FMI 2.0's fmi2Discard does), and so does the
  controller;
* the closed loop of both FMI 3.0 FMUs under fmpy's FMI 3.0 API
  (`examples/python/closed_loop.py --fmu-dir target/fmu/fmi3`) writes the CSV that
  `composer run` writes with the FMI 2.0 FMUs, byte for byte;
* misuse is an error naming FMI 3.0's calls and states, never a crash (the example FMU,
  as test_fmi_export.py checks FMI 2.0), FMU states restore exactly.
"""

import subprocess

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from conftest import built_fmu  # noqa: E402
from fmi_helpers import extracted  # noqa: E402
from project_helpers import bits  # noqa: E402

H = 1e-6
NAMES = ("AtomCavity", "FeedbackController", "Fmi2Example")
RECORD = [
    "plant.transmission", "plant.rho", "plant.rho_dot", "controller.drive",
    "controller.rho_est", "controller.rho_dot_est", "controller.triggered",
    "controller.switch_count",
]


@pytest.fixture(scope="session")
def fmi3_dir(fmu_dir):
    return fmu_dir / "fmi3"


@pytest.fixture(scope="module")
def fmu(fmi3_dir):
    """The FMI 3.0 example FMU, for conftest's md, unzipdir and vr."""
    return built_fmu(fmi3_dir, "Fmi2Example")


class Instance:
    """An FMU3Slave (fmpy's low-level FMI 3.0 API) whose logger records (status,
    category, message); instantiated on entry, freed on exit."""

    def __init__(self, md, unzipdir, token=None, name="inst"):
        self.log = []
        self.fmu = FMU3Slave(
            guid=token or md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )

    def record(self, env, status, category, message):
        self.log.append((status, category.decode(), message.decode()))

    def __enter__(self):
        self.fmu.instantiate(logMessage=self.record)
        return self

    def __exit__(self, *exc):
        self.fmu.freeInstance()

    def init(self, t0=0.0):
        self.fmu.enterInitializationMode(startTime=t0)
        self.fmu.exitInitializationMode()

    def last(self):
        return self.log[-1][2] if self.log else ""

    def run(self, vr, t0, n):
        xs = []
        for i in range(n):
            self.fmu.doStep(currentCommunicationPoint=t0 + i * H, communicationStepSize=H)
            xs.append(self.fmu.getFloat64([vr["x"]])[0])
        return xs


@pytest.mark.parametrize("name", NAMES)
def test_validate_reports_no_problems(fmi3_dir, name):
    assert validate_fmu(built_fmu(fmi3_dir, name)) == []


@pytest.mark.parametrize("name", NAMES)
def test_the_table_is_the_fmi2_table(fmi3_dir, fmu_dir, name):
    md3 = read_model_description(built_fmu(fmi3_dir, name))
    md2 = read_model_description(built_fmu(fmu_dir, name))
    assert md3.fmiVersion == "3.0" and md2.fmiVersion == "2.0"
    assert md3.guid != md2.guid
    types = {"Real": "Float64", "Integer": "Int32"}
    assert [(v.name, v.valueReference, v.causality, v.variability, v.start)
            for v in md3.modelVariables] == \
           [(v.name, v.valueReference, v.causality, v.variability, v.start)
            for v in md2.modelVariables]
    assert [v.type for v in md3.modelVariables] == \
           [types.get(v.type, v.type) for v in md2.modelVariables]
    assert [u.variable.name for u in md3.outputs] == [u.variable.name for u in md2.outputs]
    cs3, cs2 = md3.coSimulation, md2.coSimulation
    assert cs3.canGetAndSetFMUstate == cs2.canGetAndSetFMUstate
    assert cs3.canSerializeFMUstate == cs2.canSerializeFMUstate


def same_result(a, b, what):
    """Every column of fmpy's FMI 3.0 result equal to its FMI 2.0 one, bit for bit, but
    the time of the last row of a run the FMU ended: fmpy records FMI 2.0's at
    fmi2LastSuccessfulTime (the escape) and FMI 3.0's at the step's end (it reads
    lastSuccessfulTime only after an early return), where the FMU says the same time."""
    # fmpy groups its columns by type, and FMI 3.0 has more types (Int32, Int64).
    assert sorted(a.dtype.names) == sorted(b.dtype.names), what
    assert len(a) == len(b), f"{what}: {len(a)} rows against {len(b)}"
    for name in a.dtype.names:
        x, y = a[name], b[name]
        if name == "time":
            x, y = x[:-1], y[:-1]
            assert b["time"][-1] <= a["time"][-1] < b["time"][-1] + H, what
        if x.dtype.kind in "iu":  # an enumeration is Int64 in FMI 3.0, Integer in 2.0
            x, y = x.astype(np.int64), y.astype(np.int64)
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), f"{what}: column {name}"


def item(fmu, variable, name):
    """The value of enumeration item `name` of `variable`."""
    v = next(v for v in read_model_description(fmu).modelVariables if v.name == variable)
    return next(int(i.value) for i in v.declaredType.items if i.name == name)


@pytest.mark.parametrize("motion, seeds", [("three_d", (3, 7, 8)), ("two_d", (3, 4, 9))])
def test_simulate_fmu_plant_equals_fmi2_bit_for_bit(fmi3_dir, plant_fmu, motion, seeds):
    fmi3 = built_fmu(fmi3_dir, "AtomCavity")
    escaped = 0
    for seed in seeds:
        sv = {"seed": seed, "motion": item(plant_fmu, "motion", motion)}
        kw = dict(stop_time=4e-4, output_interval=H, start_values=sv)
        a, b = simulate_fmu(fmi3, **kw), simulate_fmu(plant_fmu, **kw)
        same_result(a, b, f"AtomCavity {motion} seed {seed}")
        escaped += a["time"][-1] < 4e-4 - H / 2
    # Under the constant drive some drops escape: the end of a run is compared too.
    assert escaped > 0, f"{motion}: no drop of {seeds} escaped in 400 us"


def test_simulate_fmu_controller_equals_fmi2_bit_for_bit(fmi3_dir, controller_fmu):
    fmi3 = built_fmu(fmi3_dir, "FeedbackController")
    kw = dict(stop_time=2e-4, output_interval=H, start_values={"transmission": 0.3})
    same_result(simulate_fmu(fmi3, **kw), simulate_fmu(controller_fmu, **kw),
                "FeedbackController")


@pytest.mark.parametrize("system, seeds, stop", [
    ("WaitCycle3D", (3, 7, 8), None), ("WaitCycle2D", (3, 4, 9), 1.5e-3)])
def test_fmi3_closed_loop_writes_composers_fmi2_csv(
        system, seeds, stop, closed_loop_py, composer_bin, project_root, fmi3_dir, tmp_path,
        tmp_path_factory, plant_fmu, controller_fmu):
    path = project_root / "examples" / f"{system}.mo"
    composer = str(composer_bin)
    start, default_stop, step = closed_loop_py.system_experiment(path, composer)
    unzipdirs = {n: extracted(built_fmu(fmi3_dir, n), tmp_path_factory, f"{n}3")
                 for n in ("AtomCavity", "FeedbackController")}
    for seed in seeds:
        theirs, ours = tmp_path / f"composer{seed}.csv", tmp_path / f"fmi3_{seed}.csv"
        run = subprocess.Popen(
            [composer, "run", str(path), "--set", f"seed={seed}", "--stop-time",
             repr(stop or default_stop), "--out", str(theirs), "--record", ",".join(RECORD)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        starts = closed_loop_py.system_start_values(path, [f"seed={seed}"], composer)
        header, rows, _ = closed_loop_py.simulate(
            fmi3_dir, starts, stop or default_stop, start, step, RECORD, unzipdirs)
        closed_loop_py.write_csv(ours, header, rows)
        _, err = run.communicate()
        assert run.returncode == 0, err
        assert ours.read_bytes() == theirs.read_bytes(), f"{system} seed {seed}"


# --- Misuse and FMU states, through the example FMU ---


def test_wrong_token_fails_instantiation(md, unzipdir):
    inst = Instance(md, unzipdir, token="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        inst.fmu.instantiate(logMessage=inst.record)
    assert any("instantiationToken mismatch" in m for _, _, m in inst.log), inst.log
    inst.fmu.freeLibrary()


def test_model_exchange_is_refused_with_the_reason(md, unzipdir):
    from fmpy.fmi3 import FMU3Model

    log = []
    model = FMU3Model(guid=md.guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="me")
    with pytest.raises(Exception, match="Failed to instantiate"):
        model.instantiate(logMessage=lambda env, s, c, m: log.append(m.decode()))
    assert any("Co-Simulation only" in m for m in log), log
    model.freeLibrary()


def test_values_by_their_fmi3_types(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        f.setInt64([vr["method"]], [1])
        f.setInt32([vr["seed"]], [7])
        f.setBoolean([vr["end_early"]], [True])
        inst.init()
        assert f.getInt64([vr["method"]]) == [1]
        assert f.getInt32([vr["seed"]]) == [7]
        assert f.getBoolean([vr["end_early"]]) == [True]
        assert f.getFloat64([vr["x"]]) == [1.0]
        # Each variable through the call of its type only, named in the error.
        with pytest.raises(FMICallException):
            f.getInt32([vr["x"]])
        assert "is of type Float64; read it with fmi3GetFloat64 instead of fmi3GetInt32" \
            in inst.last()
        with pytest.raises(FMICallException):
            f.getInt32([vr["method"]])
        assert "read it with fmi3GetInt64" in inst.last()
        with pytest.raises(FMICallException):
            f.getFloat32([vr["x"]])
        assert "fmi3GetFloat64 instead of fmi3GetFloat32" in inst.last()
        assert f.getFloat32([]) == []


def test_bad_values_are_errors_without_effect(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        with pytest.raises(FMICallException):
            f.setInt64([vr["method"]], [9])
        assert "not an item of enumeration Method" in inst.last()
        with pytest.raises(FMICallException):
            f.setInt64([vr["method"]], [2**40])
        assert "not an item of any enumeration" in inst.last()
        with pytest.raises(FMICallException):
            f.getFloat64([vr["x"], vr["u"]], nValues=3)
        assert "nValues = 3 but nValueReferences = 2" in inst.last()
        inst.init()
        with pytest.raises(FMICallException):
            f.setFloat64([vr["k"]], [5.0])
        assert "fixed parameter" in inst.last() and "fmi3ExitInitializationMode" in inst.last()
        assert "state StepMode" in inst.last()
        with pytest.raises(FMICallException):
            f.setFloat64([vr["u"]], [float("nan")])
        assert "not finite" in inst.last()
        with pytest.raises(FMICallException):
            f.getFloat64([4242])
        assert "unknown value reference 4242" in inst.last()
        f.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)


def test_calls_in_the_wrong_state_and_declined_calls_are_errors(md, unzipdir):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        with pytest.raises(FMICallException):
            f.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
        assert "fmi3DoStep is not allowed in state Instantiated (allowed in: StepMode)" \
            in inst.last()
        inst.init()
        with pytest.raises(FMICallException):
            f.enterEventMode()
        assert "hasEventMode is false" in inst.last()
        with pytest.raises(FMICallException):
            f.enterStepMode()
        assert "fmi3EnterStepMode" in inst.last()
        f.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
        with pytest.raises(FMICallException):
            f.doStep(currentCommunicationPoint=3 * H, communicationStepSize=H)
        assert "call fmi3DoStep from the end of the previous step" in inst.last()


def test_the_escape_is_terminate_simulation(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        f.setBoolean([vr["end_early"]], [True])
        f.setFloat64([vr["t_end"]], [1.5e-6])
        inst.init()
        assert f.doStep(currentCommunicationPoint=0.0, communicationStepSize=H) == \
            (False, False, False, H)
        event, terminate, early, last = f.doStep(
            currentCommunicationPoint=H, communicationStepSize=H)
        assert (event, terminate, early, last) == (False, True, False, 1.5e-6)
        assert f.getFloat64([vr["x"]])[0] == pytest.approx(np.exp(-1e3 * 1.5e-6), rel=1e-12)
        with pytest.raises(FMICallException):
            f.doStep(currentCommunicationPoint=last, communicationStepSize=H)
        assert "StepMode (after terminateSimulation)" in inst.last()
        f.terminate()


def test_simulate_fmu_stops_at_the_escape(fmu):
    result = simulate_fmu(fmu, stop_time=1e-3, output_interval=H,
                          start_values={"end_early": True, "t_end": 2.505e-4})
    # fmpy stamps the last row with the step's end; the values are those at the end.
    assert result["time"][-1] == pytest.approx(2.51e-4, rel=1e-12)
    assert result["x"][-1] == pytest.approx(np.exp(-1e3 * 2.505e-4), rel=1e-12)


def test_panic_in_the_model_is_fatal_not_a_crash(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        inst.fmu.setInt32([vr["panic_at_step"]], [2])
        inst.init()
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
        with pytest.raises(FMICallException) as e:
            inst.fmu.doStep(currentCommunicationPoint=H, communicationStepSize=H)
        assert e.value.status == 4
        assert "panicked" in inst.last() and "fmi3FreeInstance" in inst.last()


def test_fmu_state_get_set_and_serialize_reproduce_outputs(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        f.setFloat64([vr["sigma"]], [3.0])
        f.setInt32([vr["seed"]], [99])
        inst.init()
        inst.run(vr, 0.0, 20)
        state = f.getFMUState()
        first = inst.run(vr, 20 * H, 50)
        f.setFMUState(state)
        assert inst.run(vr, 20 * H, 50) == first
        blob = f.serializeFMUState(state)
        f.freeFMUState(state)
    with Instance(md, unzipdir, name="other") as inst:
        f = inst.fmu
        restored = f.deserializeFMUState(blob)
        f.setFMUState(restored)
        assert inst.run(vr, 20 * H, 50) == first
        f.freeFMUState(restored)
        broken = bytearray(blob)
        broken[len(broken) // 2] ^= 0xFF
        with pytest.raises(FMICallException):
            f.deserializeFMUState(bytes(broken))
        assert "checksum" in inst.last()


def test_log_categories_and_debug_logging(md, unzipdir):
    with Instance(md, unzipdir) as inst:
        with pytest.raises(FMICallException):
            inst.fmu.setDebugLogging(True, ["log%s%n"])
        assert '"log%s%n"' in inst.last()
        inst.fmu.setDebugLogging(True, ["logCalls"])
        inst.init()
        assert any(c == "logCalls" and m.startswith("fmi3ExitInitializationMode")
                   for _, c, m in inst.log), inst.log


def test_the_fmi3_example_equals_the_fmi2_example(fmu, example_fmu):
    sv = {"sigma": 2.0, "seed": 5, "method": 1}
    kw = dict(stop_time=2e-4, output_interval=H, start_values=sv)
    a, b = simulate_fmu(fmu, **kw), simulate_fmu(example_fmu, **kw)
    for name in ("x", "steps", "below_half"):
        assert [bits(float(x)) for x in a[name]] == [bits(float(x)) for x in b[name]], name
