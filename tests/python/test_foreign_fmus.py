"""FMUs written in C by hand, not by this project, run through `composer run` and
compared bit for bit with fmpy.

The FMUs (tests/foreign-fmus/, built afresh each session by the `foreign_fmus` fixture,
see foreign_fmus.py) imitate what other exporters ship:

* TypedOscillator (Dymola-style XML): declared types of every kind (Real SimpleTypes
  with quantity/unit/displayUnit/relativeQuantity/min/max/nominal/unbounded, one
  variable inheriting min/max, one overriding the unit with degC; Integer with min/max;
  Boolean; String; Enumeration), UnitDefinitions with an offset unit and display units,
  LogCategories, ModelStructure with Derivatives and dependencies/dependenciesKind,
  VendorAnnotations with nested XML; outputs x, v, T; inputs F (Real) and damped
  (Boolean); a local `setupTolerance` (the tolerance fmi2SetupExperiment received).
* VanDerPol (OpenModelica-style XML): modelName "Van der Pol oscillator", modelIdentifier
  VanDerPol; parameter mu, outputs x0, x1; DefaultExperiment tolerance 1e-6.
* ForeignLogger: calls the logger with (void*)1 as componentEnvironment, a NULL
  instanceName, a NULL category, and (while its parameter `garbage` is true, the default)
  the message pointer (const char*)1; outputs y = k * time and the step count; Real,
  Integer and Boolean value references all start at 0.
* NoOutputs: inputs u [m] and temp [degC], parameter gain, no outputs (locals acc,
  temp_max, n).
* TolerancePrinter: outputs what fmi2SetupExperiment and fmi2DoStep received (tolerance,
  toleranceDefined, start and stop time, the last communication point and step size);
  DefaultExperiment tolerance 1e-5.

The fmpy reference is fmpy.fmi2.FMU2Slave driven as `composer run` drives its FMUs
(cosim-master/src/lib.rs, composer/src/build.rs): every FMU instantiated with the system's start values,
fmi2SetupExperiment(tolerance, t0, stop), initialisation, the first CSV row read right
after it, then doStep(t0 + n h, h) with the constant h for n = 0 .. N-1 in the declared
order (Gauss-Seidel: an input takes its source's output just before its FMU steps), one
row after each step. Its logger is a ctypes callback taking raw pointers (c_void_p) that
reads a message only through a plausible pointer, so ForeignLogger runs in fmpy with its
garbage pointer on, as in the composer run; fmpy's own simulate_fmu (whose logger would
dereference it) runs ForeignLogger with `garbage = false`.
"""

import ctypes
import math
import os
import re
import shutil
import subprocess

import pytest

import fmpy  # noqa: E402  (pinned in tests/requirements.txt: a missing fmpy fails)
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import fmi2CallbackLoggerTYPE  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

import fmi_helpers  # noqa: E402
from project_helpers import bits, csv_table  # noqa: E402

# --- What the composer's messages and flags are expected to contain. Adjust here. ---

# The warning of a run that records nothing (NoOutputs alone): any one of these,
# case-insensitive.
NO_OUTPUTS_WARNING = ("nothing is recorded", "records nothing", "no outputs", "nothing to record")
# A line of the unconnected-input warning contains one of these (case-insensitive).
UNCONNECTED_WARNING = ("inputs unconnected", "input unconnected")
# The explanation after them, once.
UNCONNECTED_HELP = "  help: "
# At most this many lines of stderr for the grouped warning of two components.
UNCONNECTED_MAX_LINES = 3
# Silences the warnings.
QUIET_FLAG = "--quiet"
# The command-line tolerance, passed to every FMU's fmi2SetupExperiment.
TOLERANCE_FLAG = "--tolerance"
# A unit-mismatch error names both units.
MISMATCHED_UNITS = ("degC", "m")

# The TypedOscillator's start values for the single-FMU runs (inputs given, so no
# unconnected-input warning).
OSC = "TypedOscillator osc(k = 12, substeps = 7, F = 0.25, damped = true)"
OSC_STARTS = {"k": 12.0, "substeps": 7, "F": 0.25, "damped": True}


# --- Running the composer ---


class Run:
    """A finished `composer run`: the process, and what it left in its TMPDIR."""

    def __init__(self, proc, leftovers, out):
        self.proc = proc
        self.returncode = proc.returncode
        self.stdout = proc.stdout
        self.stderr = proc.stderr
        self.leftovers = leftovers
        self.out = out

    def why(self):
        crashed = (f" (killed by signal {-self.returncode})" if self.returncode < 0 else "")
        first = next((line for line in self.stderr.splitlines() if line.strip()), "")
        return (f"exit status {self.returncode}{crashed}: {first}\n--- stdout:\n{self.stdout}"
                f"\n--- stderr:\n{self.stderr}")

    def ok(self):
        """Asserts a clean success: exit 0 and nothing left in the temporary folder."""
        assert self.returncode == 0, self.why()
        self.clean()

    def clean(self):
        assert self.leftovers == [], (
            f"composer left {self.leftovers} in its TMPDIR (extracted FMUs must be removed)")


def composer_run(exe, system, fmu_dir, tmp_path, *args, out=None):
    """`composer run SYSTEM --fmu-path DIR --out OUT ARGS` with TMPDIR a fresh empty folder
    (checked afterwards)."""
    out = out or tmp_path / f"{system.stem}.csv"
    tmpdir = tmp_path / f"tmpdir-{len(list(tmp_path.glob('tmpdir-*')))}"
    tmpdir.mkdir()
    env = dict(os.environ, TMPDIR=str(tmpdir))
    proc = subprocess.run(
        [str(exe), "run", str(system), "--fmu-path", str(fmu_dir), "--out", str(out), *args],
        capture_output=True, text=True, env=env, timeout=300)
    return Run(proc, sorted(p.name for p in tmpdir.iterdir()), out)


def write_system(fmu_dir, name, components, connections=(), start=0.0, stop=1.0,
                 interval=0.01, tolerance=None):
    """A system file `name`.mo beside the FMUs."""
    exp = f"StartTime = {start!r}, StopTime = {stop!r}, Interval = {interval!r}"
    if tolerance is not None:
        exp += f", Tolerance = {tolerance!r}"
    lines = [f'model {name} "foreign FMUs"']
    lines += [f"  {c};" for c in components]
    lines.append("equation")
    lines += [f"  connect({a}, {b});" for a, b in connections]
    lines.append(f"  annotation(experiment({exp}));")
    lines.append(f"end {name};")
    path = fmu_dir / f"{name}.mo"
    path.write_text("\n".join(lines) + "\n")
    return path


# --- The fmpy reference ---


def plausible(ptr):
    """Whether a pointer the FMU handed the logger may be read (not NULL, not a small
    integer cast to a pointer)."""
    return ptr is not None and ptr >= 4096


class RawLog:
    """An fmi2CallbackLogger that takes raw pointers: records (environment,
    instanceName, status, category, message) with the strings read only when plausible."""

    TYPE = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int,
                            ctypes.c_void_p, ctypes.c_void_p)

    def __init__(self):
        self.records = []

        def log(env, name, status, category, message):
            text = lambda p: ctypes.string_at(p).decode(errors="replace") if plausible(p) else p  # noqa: E731
            self.records.append((env, text(name), status, text(category), text(message)))

        self.callback = self.TYPE(log)

    def callbacks(self):
        cb = fmi_helpers.callbacks(ctypes.cast(self.callback, fmi2CallbackLoggerTYPE))
        cb._keep = (self.callback,)
        return cb


class Reference:
    """One FMU in fmpy: an FMU2Slave with the RawLog logger."""

    def __init__(self, fmu_path, instance_name, tmp_path):
        self.md = read_model_description(str(fmu_path))
        self.unzipdir = extract(str(fmu_path), unzipdir=str(tmp_path / f"fmpy-{instance_name}"))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log = RawLog()
        self.fmu = fmi_helpers.slave(self.md, self.unzipdir, instance_name)
        self._callbacks = self.log.callbacks()
        self.fmu.instantiate(callbacks=self._callbacks)

    def outputs(self):
        return [v.name for v in self.md.modelVariables if v.causality == "output"]

    def kind(self, name):
        return self.vars[name].type

    def set(self, name, value):
        fmi_helpers.set_value(self.fmu, self.vars[name], value)

    def get(self, name):
        return fmi_helpers.get_value(self.fmu, self.vars[name])

    def default_tolerance(self):
        d = self.md.defaultExperiment
        return None if d is None or d.tolerance is None else float(d.tolerance)

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def steps_of(start, stop, h):
    """cosim-master/src/lib.rs, Experiment::steps."""
    return math.floor((stop - start) / h * (1.0 + 1e-12))


def reference_run(components, record, tmp_path, connections=(), start=0.0, stop=1.0,
                  interval=0.01, system_tolerance=None, cli_tolerance=None):
    """The composer's run redone in fmpy.

    components: [(instance name, FMU path, {variable: start value})] in declared order;
    connections: [("a.y", "b.u")]; record: ["a.y", ...]. Returns (header, rows, refs),
    rows as Python values (float, int, bool), refs {name: Reference} (freed)."""
    refs = {}
    try:
        for name, path, starts in components:
            r = Reference(path, name, tmp_path)
            for var, value in starts.items():
                r.set(var, value)
            refs[name] = r
        for r in refs.values():
            tol = cli_tolerance if cli_tolerance is not None else (
                system_tolerance if system_tolerance is not None else r.default_tolerance())
            r.fmu.setupExperiment(tolerance=tol, startTime=start, stopTime=stop)
            r.fmu.enterInitializationMode()
            r.fmu.exitInitializationMode()
        split = [tuple(c.split(".", 1)) for c in record]
        inputs = {}
        for a, b in connections:
            (sc, sv), (tc, tv) = a.split(".", 1), b.split(".", 1)
            inputs.setdefault(tc, []).append((sc, sv, tv))

        def row(t):
            return [t] + [refs[c].get(v) for c, v in split]

        rows = [row(start)]
        for n in range(steps_of(start, stop, interval)):
            t = start + n * interval
            for name, r in refs.items():
                for sc, sv, tv in inputs.get(name, []):
                    r.set(tv, refs[sc].get(sv))
                r.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=interval)
            rows.append(row(start + (n + 1) * interval))
        return ["time"] + list(record), rows, refs
    finally:
        for r in refs.values():
            r.free()


def assert_same(csv, header, rows, kinds):
    """The composer's CSV equals the reference bit for bit. kinds: FMI type per column."""
    got_header, got = csv_table(csv)
    assert got_header == header
    assert len(got) == len(rows), f"{len(got)} rows, fmpy has {len(rows)}"
    for i, (g, w) in enumerate(zip(got, rows)):
        assert len(g) == len(w), f"row {i}: {g}"
        for name, kind, text, want in zip(header, ["Real"] + kinds, g, w):
            where = f"row {i} (t = {w[0]!r}), column {name}: composer {text!r}, fmpy {want!r}"
            if kind == "Real":
                assert bits(float(text)) == bits(want), where
            elif kind == "Boolean":
                assert text == ("1" if want else "0"), where
            else:
                assert int(text) == want, where


def compare_with_fmpy(composer_bin, foreign_fmus, fmu_dir, tmp_path, name, components,
                      connections=(), record=None, extra=(), **experiment):
    """Runs the system in the composer and in fmpy and compares every recorded value.

    components: [(declaration, instance name, modelIdentifier, start values)]."""
    system = write_system(fmu_dir, name, [c[0] for c in components], connections,
                          **{k: v for k, v in experiment.items() if k != "cli_tolerance"})
    args = list(extra)
    if record:
        args += ["--record", ",".join(record)]
    run = composer_run(composer_bin, system, fmu_dir, tmp_path, *args)
    run.ok()
    refs = [(inst, foreign_fmus[mid], starts) for _, inst, mid, starts in components]
    if record is None:
        # Every output of every component, in declared order.
        record = []
        for inst, path, _ in refs:
            md = read_model_description(str(path))
            record += [f"{inst}.{v.name}" for v in md.modelVariables if v.causality == "output"]
    ref_exp = dict(experiment)
    ref_exp["system_tolerance"] = ref_exp.pop("tolerance", None)
    header, rows, objs = reference_run(refs, record, tmp_path, connections, **ref_exp)
    kinds = [objs[c.split(".", 1)[0]].kind(c.split(".", 1)[1]) for c in record]
    assert_same(run.out, header, rows, kinds)
    # The time column: t0 + n h, exactly.
    start, h = experiment.get("start", 0.0), experiment.get("interval", 0.01)
    assert [bits(float(r[0])) for r in csv_table(run.out)[1]] == [
        bits(start + n * h) for n in range(len(rows))]
    return run, rows, objs


# --- The FMUs themselves ---


@pytest.mark.parametrize("mid", ["TypedOscillator", "VanDerPol", "ForeignLogger",
                                 "NoOutputs", "TolerancePrinter"])
def test_fmpy_finds_the_foreign_fmu_valid(foreign_fmus, mid):
    assert validate_fmu(str(foreign_fmus[mid])) == []


@pytest.mark.parametrize("mid", ["TypedOscillator", "VanDerPol", "ForeignLogger",
                                 "NoOutputs", "TolerancePrinter"])
def test_fmpy_simulates_the_foreign_fmu(foreign_fmus, mid):
    # fmpy's logger reads every message, so ForeignLogger runs without its garbage pointer.
    starts = {"garbage": False} if mid == "ForeignLogger" else {}
    result = fmpy.simulate_fmu(str(foreign_fmus[mid]), start_time=0.0, stop_time=0.5,
                               output_interval=0.05, start_values=starts)
    assert len(result) == 11
    assert all(math.isfinite(x) for row in result for x in row.tolist() if isinstance(x, float))


def test_the_foreign_logger_really_misuses_its_logger(foreign_fmus, tmp_path):
    """What the composer must survive, as fmpy sees it through a raw-pointer logger."""
    r = Reference(foreign_fmus["ForeignLogger"], "fl", tmp_path)
    try:
        r.fmu.setupExperiment(startTime=0.0)
        r.fmu.enterInitializationMode()
        r.fmu.exitInitializationMode()
        r.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
        records = r.log.records
    finally:
        r.free()
    assert len(records) == 4, records
    assert all(env == 1 and name is None for env, name, *_ in records), records
    assert [m for *_, m in records] == [
        "ForeignLogger instantiated (environment 1, no instance name)",
        "ForeignLogger initialized (no category)",
        1,  # the garbage message pointer
        "ForeignLogger step %d",
    ]
    assert records[1][3] is None  # no category


# --- Each FMU alone: composer == fmpy ---


def test_typed_oscillator_matches_fmpy(composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path):
    run, rows, _ = compare_with_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path, "OscAlone",
        [(OSC, "osc", "TypedOscillator", OSC_STARTS)], stop=2.0, interval=0.01)
    assert len(rows) == 201
    # It oscillates and heats: the comparison is not of constants.
    assert len({r[1] for r in rows}) > 100 and rows[-1][3] > rows[0][3]
    # The summary says how the run ended and nothing of the paper's quantities.
    assert "reached the stop time" in run.stdout and "trigger" not in run.stdout, run.stdout


@pytest.mark.parametrize("type_name", ["VanDerPol", "'Van der Pol oscillator'"])
def test_van_der_pol_matches_fmpy_by_identifier_and_by_quoted_model_name(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path, type_name):
    name = "VdpById" if type_name == "VanDerPol" else "VdpByName"
    run, rows, _ = compare_with_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path, name,
        [(f"{type_name} vdp(mu = 1.5)", "vdp", "VanDerPol", {"mu": 1.5})],
        stop=5.0, interval=0.05)
    assert len(rows) == 101 and len({r[1] for r in rows}) > 50


def test_both_names_of_the_van_der_pol_give_the_same_csv(
        composer_bin, foreign_fmu_dir, tmp_path):
    outs = []
    for i, type_name in enumerate(["VanDerPol", "'Van der Pol oscillator'"]):
        system = write_system(foreign_fmu_dir, f"VdpSame{i}", [f"{type_name} vdp(mu = 0.5)"],
                              stop=1.0, interval=0.1)
        run = composer_run(composer_bin, system, foreign_fmu_dir, tmp_path)
        run.ok()
        outs.append(run.out.read_text())
    assert outs[0] == outs[1]


def test_foreign_logger_runs_without_crashing_and_matches_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path):
    # The composer run keeps `garbage` on (its default); so does the reference, through
    # the raw-pointer logger.
    run, rows, _ = compare_with_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path, "LoggerAlone",
        [("ForeignLogger fl(k = 3)", "fl", "ForeignLogger", {"k": 3.0})],
        stop=1.0, interval=0.1)
    assert [r[2] for r in rows] == list(range(11))
    assert rows[-1][1] == 3.0 * 1.0


def test_tolerance_printer_matches_fmpy_from_a_late_start(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path):
    run, rows, _ = compare_with_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path, "PrinterAlone",
        [("TolerancePrinter tp", "tp", "TolerancePrinter", {})],
        start=0.1, stop=1.1, interval=0.01)
    # Columns: time, tolerance, startTime, stopTime, lastCommunicationPoint, lastStepSize,
    # toleranceDefined, stopTimeDefined. The FMU's default tolerance reached it.
    assert rows[0][1] == 1e-5 and rows[0][6] is True
    assert all(r[5] == 0.01 for r in rows[1:]), "every step is passed the same h"


def test_no_outputs_runs_records_time_and_warns(composer_bin, foreign_fmu_dir, tmp_path):
    system = write_system(foreign_fmu_dir, "SinkOnly",
                          ["NoOutputs sink(gain = 2, u = 0.25, temp = 30)"], stop=0.5,
                          interval=0.05)
    run = composer_run(composer_bin, system, foreign_fmu_dir, tmp_path)
    run.ok()
    header, rows = csv_table(run.out)
    assert header == ["time"]
    assert [bits(float(r[0])) for r in rows] == [bits(n * 0.05) for n in range(11)]
    assert any(w in run.stderr.lower() for w in NO_OUTPUTS_WARNING), run.stderr


def test_no_outputs_locals_match_fmpy(composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path):
    run, rows, _ = compare_with_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path, "SinkLocals",
        [("NoOutputs sink(gain = 2, u = 0.25, temp = 30)", "sink", "NoOutputs",
          {"gain": 2.0, "u": 0.25, "temp": 30.0})],
        record=["sink.acc", "sink.temp_max", "sink.n"], stop=0.5, interval=0.05)
    assert rows[-1][3] == 10 and rows[-1][1] > 0


# --- Two foreign FMUs connected ---


def test_connected_foreign_fmus_with_compatible_units_match_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path):
    # osc.x [m, from its declared type] -> sink.u [m]; osc.T [degC, overriding its type's
    # K] -> sink.temp [degC, from its declared type].
    record = ["osc.x", "osc.v", "osc.T", "sink.acc", "sink.temp_max", "sink.n"]
    run, rows, _ = compare_with_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path, "OscIntoSink",
        [(OSC, "osc", "TypedOscillator", OSC_STARTS),
         ("NoOutputs sink(gain = 2)", "sink", "NoOutputs", {"gain": 2.0})],
        connections=[("osc.x", "sink.u"), ("osc.T", "sink.temp")],
        record=record, stop=1.0, interval=0.01)
    # The sink took the oscillator's position of the same step (Gauss-Seidel, osc first).
    assert rows[-1][4] != 0 and rows[-1][5] == rows[-1][3]


def test_a_unit_mismatch_fails_naming_both_units(composer_bin, foreign_fmu_dir, tmp_path):
    system = write_system(foreign_fmu_dir, "OscMismatch",
                          [OSC, "NoOutputs sink(temp = 20)"],
                          connections=[("osc.T", "sink.u")], stop=0.1)
    run = composer_run(composer_bin, system, foreign_fmu_dir, tmp_path)
    assert run.returncode > 0, run.why()
    for unit in MISMATCHED_UNITS:
        assert re.search(rf"(?<![\w/.]){re.escape(unit)}(?![\w/])", run.stderr), (
            f"does not name the unit {unit!r}:\n{run.stderr}")
    assert "unit" in run.stderr.lower(), run.stderr
    assert not run.out.exists() and not run.out.with_suffix(".csv.part").exists()
    run.clean()


# --- Warnings ---


def unconnected_lines(stderr):
    return [line for line in stderr.splitlines()
            if any(w in line.lower() for w in UNCONNECTED_WARNING)]


def test_unconnected_inputs_give_one_line_per_component_and_quiet_silences_them(
        composer_bin, foreign_fmu_dir, tmp_path):
    system = write_system(foreign_fmu_dir, "AllUnconnected",
                          ["TypedOscillator osc", "NoOutputs sink"], stop=0.1)
    run = composer_run(composer_bin, system, foreign_fmu_dir, tmp_path)
    run.ok()
    lines = unconnected_lines(run.stderr)
    assert len(lines) == 2, f"expected one line per component:\n{run.stderr}"
    osc = [line for line in lines if "osc" in line]
    sink = [line for line in lines if "sink" in line]
    assert len(osc) == 1 and len(sink) == 1, run.stderr
    assert "damped" in osc[0] and re.search(r"\bF\b", osc[0]), osc[0]
    assert "temp" in sink[0] and re.search(r"\bu\b", sink[0]), sink[0]
    assert run.stderr.count("\n") <= UNCONNECTED_MAX_LINES, (
        f"the warning takes too many lines:\n{run.stderr}")
    helps = [line for line in run.stderr.splitlines() if line.startswith(UNCONNECTED_HELP)]
    assert len(helps) == 1, f"the explanation once:\n{run.stderr}"

    quiet = composer_run(composer_bin, system, foreign_fmu_dir, tmp_path, QUIET_FLAG,
                         out=tmp_path / "quiet.csv")
    quiet.ok()
    assert unconnected_lines(quiet.stderr) == [], quiet.stderr
    assert quiet.out.read_text() == run.out.read_text()


# --- Tolerance ---


@pytest.mark.parametrize("system_tol, cli_tol", [
    (None, None), (1e-6, None), (1e-6, 1e-8), (None, 1e-7)],
    ids=["fmu-default", "system", "cli-over-system", "cli"])
def test_the_tolerance_reaching_the_fmu(composer_bin, foreign_fmus, foreign_fmu_dir,
                                        tmp_path, request, system_tol, cli_tol):
    """--tolerance over the system's experiment(Tolerance) over the FMU's
    DefaultExperiment tolerance (TolerancePrinter's: 1e-5)."""
    extra = [TOLERANCE_FLAG, repr(cli_tol)] if cli_tol is not None else []
    run, rows, _ = compare_with_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path,
        "Tolerance_" + re.sub(r"\W", "_", request.node.callspec.id),
        [("TolerancePrinter tp", "tp", "TolerancePrinter", {})],
        extra=extra, stop=0.05, interval=0.01, tolerance=system_tol, cli_tolerance=cli_tol)
    given = cli_tol if cli_tol is not None else system_tol
    want = given if given is not None else 1e-5
    # Columns: time, tolerance, startTime, stopTime, lastCommunicationPoint, lastStepSize,
    # toleranceDefined, stopTimeDefined.
    assert all(r[1] == want and r[6] is True for r in rows), rows[0]


@pytest.mark.parametrize("system_tol, cli_tol", [(None, None), (1e-6, None), (None, 1e-7)],
                         ids=["none", "system", "cli"])
def test_an_fmu_without_a_default_tolerance_gets_none_unless_one_is_given(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path, request, system_tol, cli_tol):
    """TypedOscillator's DefaultExperiment has no tolerance: with none in the system or on
    the command line, fmi2SetupExperiment gets toleranceDefined = 0 (setupTolerance 0),
    also beside an FMU that has one (TolerancePrinter keeps its own 1e-5)."""
    extra = [TOLERANCE_FLAG, repr(cli_tol)] if cli_tol is not None else []
    run, rows, _ = compare_with_fmpy(
        composer_bin, foreign_fmus, foreign_fmu_dir, tmp_path,
        "OscTolerance_" + re.sub(r"\W", "_", request.node.callspec.id),
        [("TolerancePrinter tp", "tp", "TolerancePrinter", {}),
         (OSC, "osc", "TypedOscillator", OSC_STARTS)],
        record=["tp.tolerance", "tp.toleranceDefined", "osc.setupTolerance"], extra=extra,
        stop=0.05, interval=0.01, tolerance=system_tol, cli_tolerance=cli_tol)
    given = cli_tol if cli_tol is not None else system_tol
    want_tp = given if given is not None else 1e-5
    want_osc = given if given is not None else 0.0
    assert all(r[1:] == [want_tp, True, want_osc] for r in rows), rows[0]


# --- Clean-up ---


@pytest.mark.parametrize("case", ["success-one-fmu", "success", "failed-initialisation",
                                  "check-error"])
def test_no_extracted_fmu_is_left_in_the_temp_folder(composer_bin, foreign_fmu_dir,
                                                     tmp_path, case):
    if case == "success-one-fmu":
        system = write_system(foreign_fmu_dir, "CleanOne", ["TolerancePrinter tp"], stop=0.05)
        run = composer_run(composer_bin, system, foreign_fmu_dir, tmp_path)
        run.ok()
    elif case == "success":
        system = write_system(foreign_fmu_dir, "CleanOk",
                              ["TolerancePrinter tp", "'Van der Pol oscillator' vdp", OSC],
                              stop=0.05)
        run = composer_run(composer_bin, system, foreign_fmu_dir, tmp_path)
        run.ok()
    elif case == "failed-initialisation":
        # m = 0 is inside the type's min, but the FMU refuses it in
        # fmi2EnterInitializationMode: a failure after the FMUs are extracted.
        system = write_system(foreign_fmu_dir, "CleanFail", [OSC], stop=0.05)
        run = composer_run(composer_bin, system, foreign_fmu_dir, tmp_path,
                           "--set", "osc.m=0")
        assert run.returncode > 0, run.why()
        assert "osc" in run.stderr and "m must be > 0" in run.stderr, run.stderr
    else:
        system = write_system(foreign_fmu_dir, "CleanCheck", [OSC, "NoOutputs sink"],
                              connections=[("osc.T", "sink.u")], stop=0.05)
        run = composer_run(composer_bin, system, foreign_fmu_dir, tmp_path)
        assert run.returncode > 0, run.why()
    run.clean()
