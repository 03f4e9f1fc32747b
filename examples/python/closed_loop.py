"""The closed loop of AtomCavity.fmu and FeedbackController.fmu, coupled with fmpy's
low-level API exactly as `composer run` couples them.

A master that any FMI importer can follow: it writes the same CSV as `composer run
SYSTEM.mo` (the same columns, the same values bit for bit; the test suite checks it for
every strategy example).

Usage, from a checkout after `cargo xtask fmu` (and `cargo build --release -p composer`
for reading a system file)::

    python examples/python/closed_loop.py examples/WaitCycle3D.mo --set seed=7 \
        --stop-time 3e-3 --out drop7.csv --record plant.rho,controller.drive

`--png FILE` also plots the run with matplotlib (headless, the Agg backend): rho(t),
the transmission T(t) and the controller's drive, with the trigger marked::

    python examples/python/closed_loop.py examples/WaitCycle3D.mo --set seed=8 --png drop8.png

The system file's start values come from `composer list SYSTEM.mo` (every variable the
system sets is marked `(set)`), so this script does not restate the file.
`--composer PATH` names the binary (default: target/release/composer, then `composer` on
PATH); `--fmu-dir DIR` the folder of the two FMUs (default: target/fmu; their FMI 3.0
archives, `target/fmu/fmi3`, give the same CSV). As a library:
`simulate(fmu_dir, start_values, stop_time)` returns the header and the rows.

The coupling contract
---------------------
* Both FMUs are set up with the experiment's start time t0 (`fmi2SetupExperiment`, the
  stop time defined), their start values having been set after `fmi2Instantiate`: the
  parameters and inputs the system file sets, nothing else.
* Communication points are t_n = t0 + n*h, computed from n (never by adding h up),
  and every `fmi2DoStep` is passed the same constant h (1e-6 s), not t_n+1 - t_n,
  whose last bit varies and would move the plant's substeps.
* Gauss-Seidel, plant first: before the plant steps from t_n, its `drive` is set from
  the controller's `drive` (the level the controller chose at its last sample); the
  plant steps [t_n, t_n+1]; then the controller's `transmission`, `rho_true` and
  `rho_dot_true` are set from the plant's `transmission`, `rho` and `rho_dot` of that
  interval, and the controller steps [t_n, t_n+1]. A controller step is one sample,
  taken at the END of its step (t_n+1): its trigger time is t_n+1 and the drive it
  chooses acts on the plant's next interval. So the controller's clock starts at t0
  like the plant's, with no offset.
* One CSV row per communication point: `time`, then the recorded variables read after
  both FMUs stepped (the first row right after initialisation, at t0).
* The run ends at the stop time, or when the plant returns fmi2Discard with
  fmi2Terminated (the atom escaped): then the controller does not step, and one last
  row is written at the plant's fmi2LastSuccessfulTime with the values as they are
  (the plant's after its last step, the controller's from its previous step).
* Cells are written as `composer` writes them: Reals as the shortest decimal that
  reads back to the same double, without an exponent; Booleans as 0/1; Integers and
  enumerations as integers.
"""

import argparse
import math
import pathlib
import shutil
import subprocess
import sys

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Discard,
    fmi2LastSuccessfulTime,
    fmi2Terminated,
)
from fmpy.fmi3 import FMU3Slave
import fmpy

ROOT = pathlib.Path(__file__).resolve().parents[2]

# The components in their stepping order: (instance name, FMU type).
COMPONENTS = (("plant", "AtomCavity"), ("controller", "FeedbackController"))
# Connections into each component: (input, (source component, output)).
INPUTS = {
    "plant": (("drive", ("controller", "drive")),),
    "controller": (
        ("transmission", ("plant", "transmission")),
        ("rho_true", ("plant", "rho")),
        ("rho_dot_true", ("plant", "rho_dot")),
    ),
}
# The communication step of the example systems [s].
DEFAULT_STEP = 1e-6


class Component:
    """One FMU instance, FMI 2.0 or 3.0 (by its modelDescription), with typed access
    to its variables by name."""

    def __init__(self, name, fmu_path, unzipdir=None):
        self.name = name
        self.md = read_model_description(str(fmu_path))
        self.unzipdir = unzipdir or extract(str(fmu_path))
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.log = []
        self.fmi3 = self.md.fmiVersion.startswith("3.")
        if self.fmi3:
            self._instantiate3()
        else:
            self._instantiate2()

    def _instantiate2(self):
        def logger(env, instance_name, status, category, message):
            self.log.append(message.decode(errors="replace").replace("%%", "%"))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        self.fmu.instantiate(callbacks=self.callbacks)

    def _instantiate3(self):
        def log_message(env, status, category, message):
            self.log.append(message.decode(errors="replace"))

        self.fmu = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        self.fmu.instantiate(logMessage=log_message)

    def variable(self, name):
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"{self.md.modelName} has no variable `{name}`") from None

    def _calls(self, v):
        """The get and set functions of a variable's type (FMI 2.0: Real, Integer for
        enumerations too; FMI 3.0: Float64, Int32, Int64 for enumerations)."""
        f = self.fmu
        if self.fmi3:
            calls = {"Float64": (f.getFloat64, f.setFloat64), "Int32": (f.getInt32, f.setInt32),
                     "Enumeration": (f.getInt64, f.setInt64)}
        else:
            calls = {"Real": (f.getReal, f.setReal), "Integer": (f.getInteger, f.setInteger),
                     "Enumeration": (f.getInteger, f.setInteger)}
        calls.update(Boolean=(f.getBoolean, f.setBoolean), String=(f.getString, f.setString))
        return calls[v.type]

    def get(self, name):
        """The value of a variable: float, int (Integer, enumeration) or bool."""
        v = self.variable(name)
        value = self._calls(v)[0]([v.valueReference])[0]
        return value.decode() if v.type == "String" else value

    def set(self, name, value):
        """Sets a variable; `value` may be text as `composer list` prints it (`0.05`,
        `7`, `true`, an enumeration item `three_d` or `Motion.three_d`)."""
        v = self.variable(name)
        if v.type in ("Real", "Float64"):
            value = float(value)
        elif v.type in ("Integer", "Int32"):
            value = int(value)
        elif v.type == "Enumeration":
            if isinstance(value, str) and not value.lstrip("-").isdigit():
                item = value.rsplit(".", 1)[-1]
                items = {i.name: int(i.value) for i in v.declaredType.items}
                value = items[item]
            value = int(value)
        elif v.type == "Boolean":
            if isinstance(value, str):
                value = {"true": True, "false": False}[value]
            value = bool(value)
        else:
            value = str(value).encode()
        self._calls(v)[1]([v.valueReference], [value])

    def initialize(self, start_time, stop_time):
        """The experiment's times, then initialisation (FMI 2.0: fmi2SetupExperiment
        first; FMI 3.0: fmi3EnterInitializationMode takes them)."""
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=start_time, stopTime=stop_time)
        else:
            self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def step(self, t, h):
        """One doStep; returns None, or the time at which the FMU ended the run (FMI
        2.0: fmi2Discard with fmi2Terminated; FMI 3.0: terminateSimulation)."""
        if self.fmi3:
            _, terminate, _, last = self.fmu.doStep(
                currentCommunicationPoint=t, communicationStepSize=h)
            return last if terminate else None
        try:
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            return None
        except FMICallException as e:
            if e.status != fmi2Discard:
                raise RuntimeError(f"{self.name}: fmi2DoStep at t = {t!r} s failed "
                                   f"({self.last_log()})") from e
        if not self.fmu.getBooleanStatus(fmi2Terminated):
            raise RuntimeError(f"{self.name}: fmi2Discard without fmi2Terminated at t = {t!r} s")
        try:
            return self.fmu.getRealStatus(fmi2LastSuccessfulTime)
        except FMICallException:
            return t + h

    def last_log(self):
        return self.log[-1] if self.log else "it logged nothing"

    def free(self):
        self.fmu.freeInstance()


def cell(value):
    """A CSV cell as `composer run` writes it."""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "NaN"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return np.format_float_positional(value, unique=True, trim="-")
    return '"' + str(value).replace('"', '""') + '"'


def steps(start, stop, h):
    """The number of whole steps from start to stop, as composer counts them."""
    return math.floor((stop - start) / h * (1.0 + 1e-12))


def simulate(fmu_dir, start_values, stop_time, start_time=0.0, step=DEFAULT_STEP,
             record=None, unzipdirs=None):
    """Runs the closed loop; returns (header, rows, ended_by), `ended_by` the name of
    the component that ended the run or None at the stop time.

    `start_values`: {component: {variable: value}} (values as `Component.set` takes
    them). `record`: `component.variable` names (default: every output of both FMUs,
    as `composer run` without --record). `unzipdirs`: {FMU type: folder} of FMUs
    already extracted, to extract each only once across many runs.
    """
    fmu_dir = pathlib.Path(fmu_dir)
    unzipdirs = unzipdirs or {}
    comps = {}
    try:
        for name, type_name in COMPONENTS:
            c = Component(name, fmu_dir / f"{type_name}.fmu", unzipdirs.get(type_name))
            comps[name] = c
            for var, value in start_values.get(name, {}).items():
                c.set(var, value)
        if record is None:
            record = [f"{n}.{v.name}" for n, _ in COMPONENTS
                      for v in comps[n].md.modelVariables if v.causality == "output"]
        columns = [tuple(r.split(".", 1)) for r in record]

        def row(t):
            return [t] + [comps[c].get(v) for c, v in columns]

        for c in comps.values():
            c.initialize(start_time, stop_time)
        rows = [row(start_time)]
        for n in range(steps(start_time, stop_time, step)):
            t = start_time + n * step
            for name, _ in COMPONENTS:
                c = comps[name]
                for var, (src, out) in INPUTS[name]:
                    c.set(var, comps[src].get(out))
                ended_at = c.step(t, step)
                if ended_at is not None:
                    rows.append(row(ended_at))
                    return ["time"] + list(record), rows, name
            rows.append(row(start_time + (n + 1) * step))
        return ["time"] + list(record), rows, None
    finally:
        for c in comps.values():
            c.free()


def write_csv(path, header, rows):
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(cell(x) for x in r) + "\n")


def find_composer():
    built = ROOT / "target" / "release" / "composer"
    if built.exists():
        return str(built)
    found = shutil.which("composer")
    if not found:
        sys.exit("no composer binary: build it (cargo build --release -p composer) or "
                 "pass --composer PATH")
    return found


def system_start_values(system, sets=(), composer=None, fmu_path=()):
    """{component: {variable: text}}: the start values the system file (and `--set`
    assignments such as `seed=7` or `plant.seed=7`) sets, read from `composer list`."""
    cmd = [composer or find_composer(), "list", str(system)]
    for s in sets:
        cmd += ["--set", s]
    for p in fmu_path:
        cmd += ["--fmu-path", str(p)]
    listing = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    values, component = {}, None
    for line in listing.splitlines():
        if not line.startswith(" "):
            component = line.split(" : ")[0]
            values[component] = {}
        elif line.endswith(" (set)"):
            tokens = line.split()
            values[component][tokens[0]] = tokens[-2]
    return values


def system_experiment(system, composer=None):
    """(start, stop, step) of the system's experiment annotation, from `composer check`
    (`... N steps of H s from T0 s to T1 s`)."""
    out = subprocess.run([composer or find_composer(), "check", str(system)], check=True,
                         capture_output=True, text=True).stdout
    words = out.split(" steps of ")[1].split()
    return float(words[3]), float(words[6]), float(words[0])


def column(header, rows, name):
    """The values of column `name` as floats."""
    i = header.index(name)
    return np.array([float(r[i]) for r in rows])


def trigger_time(header, rows):
    """The controller's trigger time [s] at the end of the run, or None (no trigger)."""
    if "controller.triggered" not in header or "controller.trigger_time" not in header:
        return None
    last = rows[-1]
    if not last[header.index("controller.triggered")]:
        return None
    return float(last[header.index("controller.trigger_time")])


def plot_png(path, header, rows, title):
    """rho(t), T(t) and the drive against time in microseconds, three panels, to PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    need = ["plant.rho", "plant.transmission", "controller.drive"]
    missing = [n for n in need if n not in header]
    if missing:
        raise SystemExit(f"--png needs the columns {', '.join(missing)}; record them too")
    t_us = column(header, rows, "time") * 1e6
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7), constrained_layout=True)
    panels = [
        ("plant.rho", 1e6, "ρ [µm]"),
        ("plant.transmission", 1.0, "T [photons]"),
        ("controller.drive", 1.0, "drive [photons]"),
    ]
    for ax, (name, scale, label) in zip(axes, panels):
        ax.plot(t_us, column(header, rows, name) * scale, lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    t0 = trigger_time(header, rows)
    if t0 is not None:
        for ax in axes:
            ax.axvline(t0 * 1e6, color="tab:red", lw=0.8, ls="--")
        axes[0].annotate(f"trigger {t0 * 1e6:.1f} µs", (t0 * 1e6, axes[0].get_ylim()[1]),
                         color="tab:red", va="top", ha="left", fontsize=8)
    axes[-1].set_xlabel("t [µs]")
    axes[0].set_title(title)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("system", help="a system file of the two FMUs, e.g. examples/WaitCycle3D.mo")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="as composer's --set: seed=7, plant.seed=7 (repeatable)")
    p.add_argument("--stop-time", type=float, help="instead of the experiment's StopTime")
    p.add_argument("--out", default=None, help="the CSV to write [default: SYSTEM.fmpy.csv]")
    p.add_argument("--record", default=None, help="component.variable,... [default: every output]")
    p.add_argument("--fmu-dir", default=str(ROOT / "target" / "fmu"),
                   help="the folder of the two FMUs, FMI 2.0 or 3.0 (target/fmu/fmi3) "
                        "[default: target/fmu]")
    p.add_argument("--composer", default=None, help="the composer binary")
    p.add_argument("--png", default=None, metavar="FILE.png",
                   help="also plot rho(t), T(t) and the drive to this PNG (matplotlib)")
    a = p.parse_args(argv)
    composer = a.composer or find_composer()
    start, stop, step = system_experiment(a.system, composer)
    starts = system_start_values(a.system, a.set, composer)
    record = a.record.split(",") if a.record else None
    header, rows, ended_by = simulate(a.fmu_dir, starts, a.stop_time or stop, start, step,
                                      record)
    out = a.out or str(pathlib.Path(a.system).with_suffix(".fmpy.csv"))
    write_csv(out, header, rows)
    how = f"`{ended_by}` ended the run" if ended_by else "reached the stop time"
    t0 = trigger_time(header, rows)
    trig = f"triggered at t = {t0!r} s" if t0 is not None else "no trigger"
    wrote = out
    if a.png:
        plot_png(a.png, header, rows, f"{pathlib.Path(a.system).stem} {' '.join(a.set)}")
        wrote += f" and {a.png}"
    print(f"{how} at t = {rows[-1][0]!r} s ({len(rows) - 1} steps); {trig}; wrote {wrote}")


if __name__ == "__main__":
    main()
