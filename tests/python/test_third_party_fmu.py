"""A third-party FMU, built here with pythonfmu, runs inside a system next to ours.

`DriveScaler` (y = gain * u, written below in Python) is packaged with `pythonfmu build`
and placed between the controller's `drive` and the plant's `drive` of the WaitCycle3D
loop. pythonfmu's binary uses libpython without linking it: `composer` sees the load
fail, loads the interpreter's library globally (COMPOSER_LIBPYTHON, else the shared
library of the `python3` on PATH) and loads the FMU again.

* With gain 1 the run equals the plain system's CSV byte for byte, and the scaler's
  output is the drive the controller chose one step before (the scaler is declared
  first, so it passes that drive on within the same step, as the plain connection does).
* With gain 2 (`--set scaler.gain=2`) the scaler really acts: its output is twice the
  drive and the run differs.
* A COMPOSER_LIBPYTHON that names no library fails before the run: non-zero exit, a
  message naming the FMU, the variable and the fix, no CSV and no .part.
"""

import ctypes
import os
import subprocess
import sys
import sysconfig

import pytest

from project_helpers import csv_table

pytest.importorskip("pythonfmu")

SEED = 8  # triggers, and switches 4 times before the atom escapes
RECORD = [
    "plant.transmission", "plant.rho", "plant.rho_dot", "controller.drive",
    "controller.rho_est", "controller.triggered", "controller.switch_count",
]

SLAVE = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class DriveScaler(Fmi2Slave):
    """Scales its input: y = gain * u, computed in every step."""

    description = "y = gain * u"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.gain = 1.0
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = self.gain * self.u
        return True
'''

SCALER = '  DriveScaler scaler(gain = 1) "declared first: passes on the drive of the last sample";\n'
PLAIN_DRIVE = "connect(controller.drive, plant.drive);"
SCALED_DRIVE = "connect(controller.drive, scaler.u);\n  connect(scaler.y, plant.drive);"


def libpython():
    """This interpreter's shared library, or None."""
    libdir, soname = sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("INSTSONAME")
    if not soname or ".so" not in soname:
        return None
    for candidate in (os.path.join(libdir or "", soname), soname):
        try:
            ctypes.CDLL(candidate)
            return candidate
        except OSError:
            pass
    return None


@pytest.fixture(scope="module")
def scaled_system(project_root, tmp_path_factory):
    """WaitCycle3D with a DriveScaler (built by pythonfmu) in a folder with its FMU."""
    if libpython() is None:
        v = sysconfig.get_python_version()
        pytest.skip(f"this Python ({sys.executable}) has no shared libpython, which a pythonfmu "
                    f"FMU needs in a non-Python host: on Debian `apt-get install libpython{v}`, "
                    f"or a Python built with --enable-shared")
    d = tmp_path_factory.mktemp("third_party")
    (d / "DriveScaler.py").write_text(SLAVE)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "DriveScaler.py", "-d", str(d)],
                   cwd=d, check=True, capture_output=True, text=True)
    assert (d / "DriveScaler.fmu").exists()
    # WaitCycle3D with the scaler in the drive's connection.
    source = (project_root / "examples" / "WaitCycle3D.mo").read_text()
    assert PLAIN_DRIVE in source and "  AtomCavity plant(" in source
    source = source.replace(PLAIN_DRIVE, SCALED_DRIVE).replace(
        "  AtomCavity plant(", SCALER + "  AtomCavity plant(", 1)
    (d / "WaitCycle3D.mo").write_text(source)
    return d / "WaitCycle3D.mo"


def composer_run(composer_bin, fmu_dir, system, out, *args, env=None):
    """`composer run` with this interpreter's python3 first on PATH (composer asks it
    where libpython is)."""
    e = dict(os.environ)
    e["PATH"] = os.path.dirname(sys.executable) + os.pathsep + e.get("PATH", "")
    e.pop("COMPOSER_LIBPYTHON", None)
    e.update(env or {})
    return subprocess.run(
        [str(composer_bin), "run", str(system),
         "--fmu-path", str(system.parent), "--fmu-path", str(fmu_dir),
         "--set", f"seed={SEED}", "--out", str(out), *args],
        capture_output=True, text=True, env=e, timeout=120)


@pytest.fixture(scope="module")
def plain(project_root, composer_bin, fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("plain") / "plain.csv"
    r = composer_run(composer_bin, fmu_dir, project_root / "examples" / "WaitCycle3D.mo", out,
                     "--record", ",".join(RECORD))
    assert r.returncode == 0, r.stderr
    return out


def test_a_pythonfmu_fmu_with_gain_1_leaves_the_loop_unchanged(
        scaled_system, plain, composer_bin, fmu_dir, tmp_path):
    out = tmp_path / "scaled.csv"
    r = composer_run(composer_bin, fmu_dir, scaled_system, out,
                     "--record", ",".join(RECORD + ["scaler.y"]))
    assert r.returncode == 0, r.stderr
    assert "triggered at" in r.stdout and "`plant` ended the run" in r.stdout, r.stdout
    header, rows = csv_table(out, float)
    assert header == ["time"] + RECORD + ["scaler.y"]
    # Without the scaler's column, the plain system's CSV, byte for byte.
    stripped = "".join(line.rsplit(",", 1)[0] + "\n" for line in out.read_text().splitlines())
    assert stripped == plain.read_text()
    drive, y = header.index("controller.drive"), header.index("scaler.y")
    assert [r[y] for r in rows[1:]] == [r[drive] for r in rows[:-1]]
    assert len({r[drive] for r in rows}) >= 2, "the drive never switched"


def test_the_scaler_acts_with_another_gain(scaled_system, plain, composer_bin, fmu_dir, tmp_path):
    out = tmp_path / "doubled.csv"
    r = composer_run(composer_bin, fmu_dir, scaled_system, out,
                     "--set", "scaler.gain=2", "--record", ",".join(RECORD + ["scaler.y"]))
    assert r.returncode == 0, r.stderr
    header, rows = csv_table(out, float)
    drive, y = header.index("controller.drive"), header.index("scaler.y")
    assert [r[y] for r in rows[1:]] == [2 * r[drive] for r in rows[:-1]]
    _, plain_rows = csv_table(plain, float)
    assert [r[:-1] for r in rows] != plain_rows


def test_a_bad_composer_libpython_names_the_fix_and_writes_nothing(
        scaled_system, composer_bin, fmu_dir, tmp_path):
    out = tmp_path / "never.csv"
    r = composer_run(composer_bin, fmu_dir, scaled_system, out,
                     env={"COMPOSER_LIBPYTHON": str(tmp_path / "libpython-missing.so")})
    assert r.returncode != 0
    for needle in ["DriveScaler.fmu", "needs libpython", "COMPOSER_LIBPYTHON",
                   "libpython-missing.so", "fix:", "PYTHONPATH"]:
        assert needle in r.stderr, f"lacks {needle!r}: {r.stderr}"
    assert list(tmp_path.iterdir()) == [], "a file was left behind"
