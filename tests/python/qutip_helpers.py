"""What the QuTiP cross-checks share: the paper's atom-cavity system (Jaynes-Cummings with
a driven cavity, in the frame of the probe), its steady state's correlation integrals and
the tolerance of a comparison."""

from functools import lru_cache

import numpy as np
import qutip as qt
from scipy.integrate import simpson

HBAR = 1.054571817e-34
TWO_PI_MHZ = 2 * np.pi * 1e6
G0, KAPPA, GAMMA = 110 * TWO_PI_MHZ, 14.2 * TWO_PI_MHZ, 2.6 * TWO_PI_MHZ
DELTA_CP = (-47 - -125) * TWO_PI_MHZ  # wc - wp
DELTA_AP = 125 * TWO_PI_MHZ  # wa - wp


@lru_cache(maxsize=None)
def system(n_fock):
    """a, sigma-, X = a+ s- + s+ a and the collapse operators, in n_fock photon states."""
    a = qt.tensor(qt.destroy(n_fock), qt.qeye(2))
    sm = qt.tensor(qt.qeye(n_fock), qt.destroy(2))
    x = a.dag() * sm + sm.dag() * a
    return a, sm, x, [np.sqrt(2 * KAPPA) * a, np.sqrt(2 * GAMMA) * sm]


def hamiltonian(g, drive, n_fock):
    """H at coupling g and `drive` photons on resonance (eps = kappa sqrt(drive))."""
    a, sm, x, _ = system(n_fock)
    eps = KAPPA * np.sqrt(drive)
    return DELTA_CP * a.dag() * a + DELTA_AP * sm.dag() * sm + g * x + eps * (a + a.dag())


def correlation_coefficients(h, rho, x, c_ops, tau):
    """D~ = Re int_0^inf <dX(t) dX(0)> dt and beta~ = -2 int_0^inf t Im<X(t) X(0)> dt from
    qutip.correlation_2op_1t over `tau` (which must outlast the correlation's decay),
    integrated with Simpson's rule: {"diffusion_s": D~, "friction_s2": beta~}."""
    xm = qt.expect(x, rho).real
    corr = qt.correlation_2op_1t(
        h, rho, tau, c_ops, x, x, options={"atol": 1e-13, "rtol": 1e-11, "nsteps": 10**7}
    )
    assert abs(corr[-1] - xm**2) < 1e-9 * abs(xm**2) + 1e-12, "correlation has not decayed"
    return {
        "diffusion_s": simpson((corr - xm**2).real, x=tau),
        "friction_s2": -2.0 * simpson(tau * corr.imag, x=tau),
    }


def gauss_legendre_potential(x_mean, panels):
    """U(g0) = hbar int_0^g0 <X> dg by composite Gauss-Legendre quadrature (`panels`
    panels of 8 nodes) of x_mean(g) = <X> in the steady state at g."""
    nodes, weights = np.polynomial.legendre.leggauss(8)
    h = G0 / panels
    total = 0.0
    for k in range(panels):
        mid = (k + 0.5) * h
        for x, w in zip(nodes, weights):
            total += 0.5 * h * w * x_mean(mid + 0.5 * h * x)
    return HBAR * total


def close(ours, ref, rel, scale):
    """|ours - ref| within rel of |ref|, or of the column's scale where ref is ~0."""
    return abs(ours - ref) <= rel * max(abs(ref), 1e-6 * scale)
