"""An fmpy master and `composer run` write the same CSV, bit for bit.

The independent master is `examples/python/closed_loop.py`: fmpy's low-level API, the
natural Gauss-Seidel master (both FMUs' clocks from the experiment's start time, the
constant communication step h, the plant stepped first with the drive the controller
chose, then the controller with the plant's outputs of that interval). It takes the
system's start values from `composer list SYSTEM.mo` (the `(set)` ones), so nothing here
restates an example file.

For every strategy example, 3D and 2D, and three seeds each (drops that trigger and one
that does not; runs that end when the atom escapes, with composer's last row at
fmi2LastSuccessfulTime, and runs that reach the stop time), the two CSVs have the same
header and the same rows: every cell parsed to the same double (compared by its bits),
and the same text. Both read with `fmpy.util.read_csv`.
"""

import pathlib
import subprocess

import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.util import read_csv  # noqa: E402

from fmi_helpers import extracted  # noqa: E402
from project_helpers import bits, csv_table  # noqa: E402

RECORD = [
    "plant.transmission", "plant.rho", "plant.rho_dot", "controller.drive",
    "controller.rho_est", "controller.rho_dot_est", "controller.triggered",
    "controller.switch_count",
]
SEEDS_3D = (3, 7, 8)  # 3 does not trigger; 7 and 8 trigger (8 switches most)
# 9 does not trigger; in WaitCycle2D, ConstantExhi2D and ConstantHi2D, 3 or 4 is still
# trapped at the stop time
SEEDS_2D = (3, 4, 9)
STOP_2D = 1.5e-3  # the 2D examples run to 30 ms; a drop's first 1.5 ms keep the suite fast
SYSTEMS = [
    ("WaitCycle3D", SEEDS_3D, None),
    ("OpenLoop45us3D", SEEDS_3D, None),
    ("OpenLoop35us3D", SEEDS_3D, None),
    ("Naive3D", SEEDS_3D, None),
    ("PerfectSensing3D", SEEDS_3D, None),
    ("WaitCycle2D", SEEDS_2D, STOP_2D),
    ("ConstantExhi2D", SEEDS_2D, STOP_2D),
    ("ConstantHi2D", SEEDS_2D, STOP_2D),
    ("OpenLoop40us2D", SEEDS_2D, STOP_2D),
]


@pytest.fixture(scope="module")
def composer(composer_bin, plant_fmu, controller_fmu):
    """composer, with both FMUs built (the fmpy master finds them in fmu_dir)."""
    return str(composer_bin)


@pytest.fixture(scope="module")
def unzipdirs(plant_fmu, controller_fmu, tmp_path_factory):
    """Each FMU extracted once for all the runs of the module."""
    return {pathlib.Path(fmu).stem: extracted(fmu, tmp_path_factory)
            for fmu in (plant_fmu, controller_fmu)}


def compare(ours: pathlib.Path, theirs: pathlib.Path, what: str):
    header, mine = csv_table(ours)
    ref_header, ref = csv_table(theirs)
    assert header == ref_header, f"{what}: header"
    assert len(mine) == len(ref), f"{what}: {len(mine)} rows, composer {len(ref)}"
    for i, (a, b) in enumerate(zip(mine, ref)):
        for name, x, y in zip(ref_header, a, b):
            assert bits(x) == bits(y), f"{what}: row {i} ({b[0]} s), {name}: fmpy {x}, composer {y}"
    assert ours.read_bytes() == theirs.read_bytes(), f"{what}: same values, different text"
    for path in (ours, theirs):
        traj = read_csv(path)
        assert list(traj.dtype.names) == ref_header, f"{what}: read_csv({path.name}) names"
        assert len(traj) == len(ref)
        assert traj["time"][-1] == float(ref[-1][0])


@pytest.mark.parametrize("system, seeds, stop_time", SYSTEMS, ids=[s[0] for s in SYSTEMS])
def test_fmpy_master_writes_composers_csv_bit_for_bit(
        system, seeds, stop_time, closed_loop_py, composer, project_root, fmu_dir, unzipdirs, tmp_path):
    path = project_root / "examples" / f"{system}.mo"
    start, default_stop, step = closed_loop_py.system_experiment(path, composer)
    stop = stop_time or default_stop
    triggered, endings = 0, set()
    for seed in seeds:
        what = f"{system} seed {seed}"
        theirs, ours = tmp_path / f"composer{seed}.csv", tmp_path / f"fmpy{seed}.csv"
        # composer runs on the other core while fmpy's master runs here.
        run = subprocess.Popen(
            [composer, "run", str(path), "--set", f"seed={seed}", "--stop-time", repr(stop),
             "--out", str(theirs), "--record", ",".join(RECORD)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        starts = closed_loop_py.system_start_values(path, [f"seed={seed}"], composer)
        assert starts["plant"]["seed"] == str(seed) and "motion" in starts["plant"], starts
        assert "strategy" in starts["controller"], starts
        header, rows, ended_by = closed_loop_py.simulate(
            fmu_dir, starts, stop, start, step, RECORD, unzipdirs)
        closed_loop_py.write_csv(ours, header, rows)
        out, err = run.communicate()
        assert run.returncode == 0, f"{what}: composer run failed: {err}"
        assert (f"`{ended_by}` ended the run" if ended_by else "reached the stop time") in out, \
            f"{what}: fmpy's master: ended by {ended_by}; composer: {out}"
        compare(ours, theirs, what)
        triggered += rows[-1][1 + RECORD.index("controller.triggered")]
        endings.add(ended_by)
    # The seeds must exercise the strategy and the last row of an escape.
    assert 0 < triggered < len(seeds), f"{system}: {triggered} of {len(seeds)} drops triggered"
    assert "plant" in endings, f"{system}: no drop escaped"
