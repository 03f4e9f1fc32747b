#!/usr/bin/env python3
"""Times the FeedbackController FMU alone at 1 us, every output written to CSV, in
`composer run`, libcosim, Ecos and fmpy, in one process tree, and prints each host's time
per step, its ratio to the composer's and the size of what it wrote.

    .venv/bin/python paper-study/scripts/bench_hosts.py [--steps 200000]
        [--fmpy-steps 20000] [--reps 3] [--composer BIN] [--fmu-dir DIR]

Needs `cargo xtask fmu --integer-enums` (libcosim and Ecos read no FMI 2.0 Enumeration,
so every host runs the same Integer-form FMU, target/fmu/integer-enums/) and `cargo build
--release -p composer-cli`. A benchmark, not a test: the times move with the machine's
load, so they are printed, never asserted; the rounds alternate the hosts so the load
falls on all of them alike.

Each host runs in a child process of this script, the way a user runs it:

* composer: `composer run` of a one-component system, CSV of every output (its default);
  and the same run to an Arrow IPC file (`--out FILE.arrow`).
* libcosim (libcosimpy): an execution of one local slave, a file observer configured to
  write every output, stepped to the stop time.
* Ecos (ecospy): a structure of one model, a CSV writer registered for every output.
* fmpy: `simulate_fmu` with output_interval = 1 us and every output, then `write_csv`.

A child's start-up (interpreter, FMU extraction, loading, instantiation) is taken off:
the wall time of a 1-step run is subtracted from the long run's and the difference
divided by the steps that remain. The controller's `transmission` input stays at its
start value 0 in every host, so every step does the same work. Before timing, every
host's CSV of a short run has the composer's rows and columns, and its values agree
with the composer's to the digits the host writes.
"""

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
H = 1e-6
NAME = "controller"


def fmu_path(fmu_dir):
    return fmu_dir / "FeedbackController.fmu"


def outputs(fmu):
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    return [v for v in md.modelVariables if v.causality == "output"]


# --- the children: one run of one host, to `out` ---


def run_composer(composer, fmu, steps, out, tmp):
    mo = tmp / "ControllerAlone.mo"
    mo.write_text(
        'model ControllerAlone "the feedback controller alone"\n'
        f"  FeedbackController {NAME};\n"
        f"  annotation(experiment(StartTime = 0, StopTime = {steps}e-6, Interval = 1e-6));\n"
        "end ControllerAlone;\n")
    subprocess.run([str(composer), "run", str(mo), "--quiet", "--fmu-path", str(fmu.parent),
                    "--out", str(out)], check=True, stdout=subprocess.DEVNULL)


def run_libcosim(fmu, steps, out, tmp):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy._internal import libcosimc, wrap_function
    from ctypes import POINTER, c_char_p

    log_output_level(CosimLogLevel.ERROR)
    cfg = tmp / "LogConfig.xml"
    cfg.write_text(
        "<simulators>\n"
        f'  <simulator name="{NAME}" decimationFactor="1">\n'
        + "".join(f'    <variable name="{v.name}"/>\n' for v in outputs(fmu))
        + "  </simulator>\n</simulators>\n")
    ex = CosimExecution.from_step_size(step_size=round(H * 1e9))
    ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name=NAME))
    # libcosimpy 0.0.6 leaves the configured file observer out of its API; the C
    # function it would wrap is called here.
    create = wrap_function(lib=libcosimc(), funcname="cosim_file_observer_create_from_cfg",
                           argtypes=[c_char_p, c_char_p], restype=POINTER(CosimObserver))
    observer = CosimObserver(CosimObserver._CosimObserver__create_key,
                             create(str(out.parent).encode(), str(cfg).encode()))
    ex.add_observer(observer)
    assert ex.step(steps), "libcosim's run failed"
    del ex
    del observer
    (found,) = out.parent.glob(f"{NAME}_*.csv")
    found.rename(out)


def run_ecos(fmu, steps, out, tmp):
    from ecospy import EcosSimulation, EcosSimulationStructure
    from ecospy.lib import EcosLib

    EcosLib().set_log_level("warn")
    ss = EcosSimulationStructure()
    ss.add_model(NAME, str(fmu))
    sim = EcosSimulation(step_size=H, structure=ss)
    sim.add_csv_writer(str(out), identifiers=[f"{NAME}::{v.name}" for v in outputs(fmu)])
    sim.init()
    sim.step(steps)
    sim.terminate()
    sim.free()


def run_fmpy(fmu, steps, out, tmp):
    from fmpy import simulate_fmu
    from fmpy.util import write_csv

    names = [v.name for v in outputs(fmu)]
    result = simulate_fmu(str(fmu), stop_time=steps * H, output_interval=H, output=names)
    write_csv(str(out), result)


def run_composer_arrow(composer, fmu, steps, out, tmp):
    arrow = out.with_suffix(".arrow")
    run_composer(composer, fmu, steps, arrow, tmp)
    arrow.rename(out)


CHILDREN = {"libcosim": run_libcosim, "Ecos": run_ecos, "fmpy": run_fmpy}


# --- the parent: checks, rounds, the table ---


def child(host, steps, out, a):
    """Wall time of one run of `host` in a child process [s]."""
    cmd = [sys.executable, __file__, "--child", host, "--steps", str(steps), "--out",
           str(out), "--fmu-dir", str(a.fmu_dir), "--composer", str(a.composer)]
    start = time.perf_counter()
    subprocess.run(cmd, check=True)
    return time.perf_counter() - start


def read_table(path, host):
    """{column: [cells]} of a host's CSV (or Arrow file), its columns named by the
    variable alone."""
    if host == "composer-arrow":
        import pyarrow.ipc

        table = pyarrow.ipc.open_file(str(path)).read_all().to_pydict()
        text = {bool: lambda b: str(int(b)), int: str, float: repr}
        return {c.split(".")[-1]: [text[type(x)](x) for x in xs] for c, xs in table.items()}
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = [h.strip().strip('"').split("::")[-1].split(".")[-1].split(" ")[0].split("[")[0]
              for h in rows[0]]
    return {h: [r[k].strip() for r in rows[1:]] for k, h in enumerate(header)}


def number(cell):
    """A CSV cell as a float; Booleans as 0 and 1, however the host spells them."""
    return {"true": 1.0, "false": 0.0}.get(cell.lower()) if cell.isalpha() else float(cell)


def agree(host, got, want, names):
    """The host's CSV has the composer's rows and each output's values, to the digits it
    writes (Ecos writes 6 decimal places; the composer's Arrow file, exactly)."""
    for name in names:
        g, w = got.get(name), want[name]
        assert g is not None, f"{host}: no column {name} (columns {sorted(got)})"
        # A host may also write the start row (t = 0); compare the rows after steps.
        g = g[len(g) - len(w) + 1:] if len(g) >= len(w) else g
        w = w[1:]
        assert len(g) == len(w), f"{host}: {len(g)} rows of {name}, composer {len(w)}"
        for k, (x, y) in enumerate(zip(g, w)):
            x, y = number(x), number(y)
            if host == "composer-arrow":
                assert x == y, f"{host}: {name} in step {k + 1}: {g[k]} against {w[k]}"
                continue
            digits = len(g[k].split(".")[1]) if "." in g[k] and "e" not in g[k].lower() else 15
            assert abs(x - y) <= max(0.5 * 10.0 ** -digits, 1e-15 * abs(y)) * 1.0001, (
                f"{host}: {name} in step {k + 1}: {g[k]} against the composer's {w[k]}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200_000,
                    help="steps of the long run (composer, libcosim, Ecos)")
    ap.add_argument("--fmpy-steps", type=int, default=20_000, help="steps of fmpy's long run")
    ap.add_argument("--reps", type=int, default=3, help="rounds over every host")
    ap.add_argument("--composer", type=Path, default=ROOT / "target" / "release" / "composer")
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "target" / "fmu" / "integer-enums",
                    help="the folder of the Integer-form FeedbackController.fmu")
    ap.add_argument("--child", choices=["composer", "composer-arrow", *CHILDREN],
                    help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    fmu = fmu_path(a.fmu_dir)

    if a.child:
        with tempfile.TemporaryDirectory() as tmp:
            if a.child == "composer":
                run_composer(a.composer, fmu, a.steps, a.out, Path(tmp))
            elif a.child == "composer-arrow":
                run_composer_arrow(a.composer, fmu, a.steps, a.out, Path(tmp))
            else:
                CHILDREN[a.child](fmu, a.steps, a.out, Path(tmp))
        return

    for p, fix in [(fmu, "cargo xtask fmu --integer-enums"),
                   (a.composer, "cargo build --release -p composer-cli")]:
        if not p.exists():
            sys.exit(f"error: {p} is missing: run `{fix}` first")
    hosts = ["composer", "composer-arrow", "libcosim", "Ecos", "fmpy"]
    long_steps = {h: a.fmpy_steps if h == "fmpy" else a.steps for h in hosts}
    names = [v.name for v in outputs(fmu)]

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        # The same run in every host: a short run's CSV against the composer's.
        check = 2000
        tables = {}
        for h in hosts:
            out = tmp / f"check_{h}.csv"
            child(h, check, out, a)
            tables[h] = read_table(out, h)
        for h in hosts[1:]:
            agree(h, tables[h], tables["composer"], names)
        print(f"FeedbackController alone, {len(names)} outputs to CSV: "
              f"{', '.join(hosts[1:])} agree with composer run over {check} steps")

        per_step = {h: [] for h in hosts}
        bytes_per_row = {}
        for _ in range(a.reps):
            for h in hosts:
                out = tmp / f"{h}.csv"
                short = child(h, 1, out, a)
                long = child(h, long_steps[h], out, a)
                per_step[h].append((long - short) / (long_steps[h] - 1))
                bytes_per_row[h] = out.stat().st_size / long_steps[h]
    med = statistics.median
    base = med(per_step["composer"])
    print(f"\n| host | per 1 us step (median of {a.reps}; range) | against composer run "
          f"| file bytes a row |")
    print("|---|---|---|---|")
    for h in hosts:
        xs = per_step[h]
        print(f"| {h} ({long_steps[h]} steps) | {med(xs) * 1e6:.2f} µs "
              f"({min(xs) * 1e6:.2f}–{max(xs) * 1e6:.2f}) | {med(xs) / base:.1f}× "
              f"| {bytes_per_row[h]:.0f} |")


if __name__ == "__main__":
    main()
