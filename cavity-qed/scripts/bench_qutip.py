#!/usr/bin/env python3
"""Times QuTiP's steadystate against cavity-qed's steady state (+ D~ and beta~) for the
same point, in one run, and prints the ratio.

    .venv/bin/python cavity-qed/scripts/bench_qutip.py [--fock 8] [--g 0.9] [--drive 0.3]

Needs `cargo build --release -p cavity-qed` first. A benchmark, not a test: the ratio
moves with the machine's load, so it is printed, never asserted.
"""

import argparse
import subprocess
import time
from pathlib import Path

import numpy as np
import qutip as qt

ROOT = Path(__file__).resolve().parents[2]
CLI = ROOT / "target" / "release" / "cavity-qed"


def qutip_steadystate_seconds(fock, g_over_g0, drive, reps):
    tp = 2 * np.pi * 1e6
    g0, kappa, gamma = 110 * tp, 14.2 * tp, 2.6 * tp
    a = qt.tensor(qt.destroy(fock), qt.qeye(2))
    sm = qt.tensor(qt.qeye(fock), qt.destroy(2))
    h = (78 * tp * a.dag() * a + 125 * tp * sm.dag() * sm
         + g_over_g0 * g0 * (a.dag() * sm + sm.dag() * a) + kappa * np.sqrt(drive) * (a + a.dag()))
    c_ops = [np.sqrt(2 * kappa) * a, np.sqrt(2 * gamma) * sm]
    qt.steadystate(h, c_ops)
    start = time.perf_counter()
    for _ in range(reps):
        qt.steadystate(h, c_ops)
    return (time.perf_counter() - start) / reps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fock", type=int, default=8)
    ap.add_argument("--g", type=float, default=0.9)
    ap.add_argument("--drive", type=float, default=0.3)
    ap.add_argument("--reps", type=int, default=30)
    args = ap.parse_args()
    out = subprocess.run(
        [str(CLI), "timing", "--fock", str(args.fock), "--g", str(args.g), "--drive", str(args.drive), "--reps", "2000"],
        check=True, capture_output=True, text=True).stdout.strip().splitlines()
    ours = dict(zip(out[0].split(","), out[1].split(",")))
    ours_s = float(ours["steady_state_with_d_beta_us"]) * 1e-6
    theirs_s = qutip_steadystate_seconds(args.fock, args.g, args.drive, args.reps)
    print(f"N = {args.fock}, g/g0 = {args.g}, drive = {args.drive}")
    print(f"QuTiP {qt.__version__} steadystate alone:        {theirs_s * 1e6:10.1f} us")
    print(f"cavity-qed steady state + D~ + beta~:  {ours_s * 1e6:10.1f} us")
    print(f"ratio (QuTiP / ours):                  {theirs_s / ours_s:10.1f}x")
    print(f"cavity-qed table for drive {args.drive} ({ours['table_intervals']} intervals, "
          f"N = {ours['table_fock_states']}): {float(ours['table_ms']):.1f} ms")


if __name__ == "__main__":
    main()
