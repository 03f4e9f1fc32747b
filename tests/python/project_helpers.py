"""What the cross-tool tests share beyond fmpy: where the project and its built programs
are, how their CSV files and output read, and the feedback controller's estimators as
scipy and numpy compute them.

Plain functions (fixtures are in conftest.py); nothing here imports fmpy or QuTiP.
"""

import csv
import os
import pathlib
import struct
import subprocess

import numpy as np
import pytest

COMPOSER_BUILD = "cargo build --release -p composer-cli --bins"
CAVITY_QED_BUILD = "cargo build --release -p cavity-qed --features clap --bin cavity-qed"

# --- Where things are ---


def project_root() -> pathlib.Path:
    """The workspace root (env PROJECT_ROOT, set by `cargo xtask test`)."""
    root = os.environ.get("PROJECT_ROOT")
    if root:
        return pathlib.Path(root)
    return pathlib.Path(__file__).resolve().parents[2]


def release_binary(name, build, root=None, missing=pytest.fail) -> pathlib.Path:
    """target/release/`name`; where it is not built, `missing` (pytest.fail, or
    pytest.skip) says so and names the `build` command."""
    exe = (root or project_root()) / "target" / "release" / name
    if not exe.exists():
        missing(f"{exe} is missing: run `{build}`")
    return exe


# --- CSV ---


def csv_dicts(path) -> list:
    """The rows of a CSV file with a header, each a {column: text} dict."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def csv_table(path, cell=str):
    """(header, rows) of a CSV file, each row a list of its cells passed through `cell`."""
    with open(path, newline="") as f:
        header, *rows = csv.reader(f)
    return header, [[cell(x) for x in row] for row in rows]


def num(text):
    """A CSV cell as a float, None for an empty one."""
    return float(text) if text != "" else None


def bits(x) -> bytes:
    """The bits of the double `x` (a float or its text), for exact comparisons."""
    return struct.pack("<d", float(x))


def cell_is(cell: str, value) -> bool:
    """A cell of the composer's CSV against a value another reader returned: Booleans as
    0/1, Integers exactly, Reals bit for bit."""
    if isinstance(value, bool):
        return cell == ("1" if value else "0")
    if isinstance(value, int):
        return int(cell) == value
    return bits(cell) == bits(value)


def composer(composer_bin, *args, check=True) -> subprocess.CompletedProcess:
    """`composer ARGS`, its output captured; with `check`, it must succeed."""
    run = subprocess.run([str(composer_bin), *map(str, args)], capture_output=True, text=True)
    if check:
        assert run.returncode == 0, run.stderr
    return run


# --- The physics core's CLI ---

COEFFICIENTS_HEADER = (
    "g_over_g0,re_a,im_a,abs_a_sq,photons,excited,x_mean,diffusion_s,friction_s2,potential_J"
)


def cavity_qed(*args) -> subprocess.CompletedProcess:
    """`target/release/cavity-qed ARGS`, its output as text (its status not checked)."""
    exe = release_binary("cavity-qed", CAVITY_QED_BUILD)
    return subprocess.run([str(exe), *args], capture_output=True, text=True)


def coefficient_rows(drive, gs, *extra) -> list:
    """`cavity-qed coefficients --drive DRIVE --g G1,G2,.. EXTRA`: a row per g/g0, each a
    {column: float} dict (the header checked against COEFFICIENTS_HEADER)."""
    out = cavity_qed("coefficients", "--drive", str(drive), "--g", ",".join(map(str, gs)), *extra)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert lines[0] == COEFFICIENTS_HEADER
    return [dict(zip(lines[0].split(","), map(float, line.split(",")))) for line in lines[1:]]


# --- The feedback controller's estimators, as scipy and numpy compute them ---


def rc(fc, dt, T):
    """The controller's RC low-pass from rest: scipy.signal.lfilter with
    alpha = -expm1(-2 pi fc dt)."""
    import scipy.signal

    alpha = -np.expm1(-2 * np.pi * fc * dt)
    return scipy.signal.lfilter([alpha], [1.0, -np.exp(-2 * np.pi * fc * dt)], T)


def check_lfilter(got, want):
    """Agreement to 1e-12 of the signal's scale, and pointwise relative where it is not
    near 0."""
    scale = np.abs(want).max()
    assert np.max(np.abs(got - want)) <= 1e-12 * scale
    big = np.abs(want) > 1e-3 * scale
    assert np.max(np.abs(got[big] / want[big] - 1)) <= 1e-12


def window_slopes(y, k0, n, dt):
    """numpy.polyfit's slope of every full window of n samples of `y` from k0 on:
    (windows, slopes), windows[i] ending at sample k0 + n - 1 + i."""
    windows = np.lib.stride_tricks.sliding_window_view(y[k0:], n)
    return windows, np.polyfit(dt * np.arange(n), windows.T, 1)[0]


def polyfit_floor(windows_max, n, dt):
    """numpy.polyfit (an SVD least-squares solve) has a rounding floor of its own, about
    1e-16 of the window's value scale per window length: visible, relative, on windows
    whose slope is ~1000x below typical (where polyfit is off by up to ~6e-12 relative,
    while the controller's slope is the exact least-squares slope to 2 ulps; see
    test_feedback_reference.py, which checks that in rational arithmetic). The scale of
    that floor, max|y| / (N dt); slopes are held to 1e-12 relative plus 1e-14 of it."""
    return windows_max / (n * dt)


def slope_tolerance(want, windows_max, n, dt):
    """1e-12 of polyfit's slope plus 1e-14 of its rounding floor (see polyfit_floor)."""
    return 1e-12 * np.abs(want) + 1e-14 * polyfit_floor(windows_max, n, dt)
