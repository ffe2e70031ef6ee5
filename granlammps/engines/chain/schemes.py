"""One step of each fixed-step scheme of the chain engine, for ``u'' = a(u)`` (compiled, one chain).

Schemes (``SCHEMES``; force evaluations per step in brackets):

* ``rk4`` [4]: classical Runge-Kutta on the first-order system (u, v).
* ``rkn4`` [3]: the classical fourth-order Runge-Kutta-Nystrom method with nodes
  c = (0, 1/2, 1) (Hairer, Norsett & Wanner, *Solving ODEs I*, 2nd ed., §II.14):
  k1 = a(u), k2 = a(u + h/2 v + h^2/8 k1), k3 = a(u + h v + h^2/2 k2),
  u' = u + h v + h^2/6 (k1 + 2 k2), v' = v + h/6 (k1 + 4 k2 + k3).
* ``bm6`` [6, FSAL]: the symmetric symplectic RKN method SRKN_6^b of Blanes & Moan,
  "Practical symplectic partitioned Runge-Kutta and Runge-Kutta-Nystrom methods",
  J. Comput. Appl. Math. 142 (2002) 313-330, Table 3 (order 4, 7 kicks, the last kick's
  force is the next step's first): kick b1, drift a1, kick b2, ..., drift a1, kick b1.
  Its error constants are far smaller than those of the 4th-order Forest-Ruth/Yoshida
  composition; tests/test_chain_schemes.py checks its order on a smooth problem.
* ``verlet`` [1, FSAL]: velocity Verlet (kick-drift-kick), the scheme of LAMMPS' ``fix nve``.

Each ``step_*`` advances ``ub, vb`` (one chain) by ``h`` in place; ``acc`` holds a(ub) on entry
and, for the FSAL schemes, a(ub) of the new state on return (forces f, f2 then belong to it too).
The NumPy reference of each scheme is in :mod:`granlammps.engines.chain.reference`, with the same
arithmetic in the same order (bit-identical results, tests/test_chain_speed_paths.py).
"""
from __future__ import annotations

from granlammps.engines.chain.kernels_base import NO_RC, accel, njit

#: the chain engine's default scheme (benchmarks/README.md, "Chain-engine schemes": at the dt rule's step
#: bm6 costs about what rk4 does per step and its peak-force error is 6-15x smaller on the ordered
#: chain, ~5x on the random one)
DEFAULT = "bm6"
#: scheme name -> (id in the compiled loop, force evaluations per step, first-same-as-last)
SCHEMES = {"rk4": (0, 4, False), "rkn4": (1, 3, False), "bm6": (2, 6, True), "verlet": (3, 1, True)}

# Blanes & Moan (2002), Table 3, SRKN_6^b (the drifts a_i, the kicks b_i; a3, b4 from consistency)
BM_A1, BM_A2 = 0.245298957184271, 0.604872665711080
BM_A3 = 0.5 - (BM_A1 + BM_A2)
BM_B1, BM_B2, BM_B3 = 0.0829844064174052, 0.396309801498368, -0.0390563049223486
BM_B4 = 1.0 - 2.0 * (BM_B1 + BM_B2 + BM_B3)
#: the 13 sub-steps of one bm6 step: (kick weight, drift weight), kick first; the final kick b1 after them
BM6_STAGES = ((BM_B1, BM_A1), (BM_B2, BM_A2), (BM_B3, BM_A3), (BM_B4, BM_A3), (BM_B3, BM_A2), (BM_B2, BM_A1))


@njit(cache=True, nogil=True, **NO_RC)
def step_rk4(ub, vb, acc, h, P, f, f2, w):
    """Classical RK4 (acc = a(ub) in, unchanged).  w: work rows us, vs, sv, sa, a (5, n)."""
    n = ub.shape[0]  # the work rows cut to the chain's (active) length: stages evaluate forces on all of us
    us, vs, sv, sa, a = w[0][:n], w[1][:n], w[2][:n], w[3][:n], w[4][:n]
    h2, h6 = 0.5 * h, h / 6.0
    for i in range(n):  # stage 2 state: u2, v2
        us[i] = ub[i] + h2 * vb[i]
        vs[i] = vb[i] + h2 * acc[i]
        sv[i] = vs[i]
    accel(us, P, f, f2, a)
    for i in range(n):  # stage 3 state: u3 = u + h2 v2, v3 = v + h2 a2
        us[i] = ub[i] + h2 * vs[i]
        vs[i] = vb[i] + h2 * a[i]
        sv[i] += vs[i]
        sa[i] = a[i]
    accel(us, P, f, f2, a)
    for i in range(n):  # stage 4 state: u4 = u + h v3, v4 = v + h a3
        us[i] = ub[i] + h * vs[i]
        vs[i] = vb[i] + h * a[i]
        sa[i] += a[i]
    accel(us, P, f, f2, a)
    for i in range(n):
        ub[i] += h6 * (vb[i] + 2.0 * sv[i] + vs[i])
        vb[i] += h6 * (acc[i] + 2.0 * sa[i] + a[i])


@njit(cache=True, nogil=True, **NO_RC)
def step_rkn4(ub, vb, acc, h, P, f, f2, w):
    """Three-stage RKN4 (acc = k1 = a(ub) in, unchanged).  w rows: us, k2, k3."""
    n = ub.shape[0]
    us, k2, k3 = w[0][:n], w[1][:n], w[2][:n]
    h2, h28, hh2, hh6, h6 = 0.5 * h, h * h / 8.0, 0.5 * h * h, h * h / 6.0, h / 6.0
    for i in range(n):
        us[i] = ub[i] + h2 * vb[i] + h28 * acc[i]
    accel(us, P, f, f2, k2)
    for i in range(n):
        us[i] = ub[i] + h * vb[i] + hh2 * k2[i]
    accel(us, P, f, f2, k3)
    for i in range(n):
        ub[i] += h * vb[i] + hh6 * (acc[i] + 2.0 * k2[i])
        vb[i] += h6 * (acc[i] + 4.0 * k2[i] + k3[i])


@njit(cache=True, nogil=True, **NO_RC)
def _kick_drift(ub, vb, acc, kick, drift):
    for i in range(ub.shape[0]):
        vb[i] += kick * acc[i]
        ub[i] += drift * vb[i]


@njit(cache=True, nogil=True, **NO_RC)
def step_bm6(ub, vb, acc, h, P, f, f2, w):
    """Blanes-Moan SRKN_6^b (acc = a(ub) in; a of the new state out)."""
    _kick_drift(ub, vb, acc, BM_B1 * h, BM_A1 * h)
    accel(ub, P, f, f2, acc)
    _kick_drift(ub, vb, acc, BM_B2 * h, BM_A2 * h)
    accel(ub, P, f, f2, acc)
    _kick_drift(ub, vb, acc, BM_B3 * h, BM_A3 * h)
    accel(ub, P, f, f2, acc)
    _kick_drift(ub, vb, acc, BM_B4 * h, BM_A3 * h)
    accel(ub, P, f, f2, acc)
    _kick_drift(ub, vb, acc, BM_B3 * h, BM_A2 * h)
    accel(ub, P, f, f2, acc)
    _kick_drift(ub, vb, acc, BM_B2 * h, BM_A1 * h)
    accel(ub, P, f, f2, acc)
    b1 = BM_B1 * h
    for i in range(ub.shape[0]):
        vb[i] += b1 * acc[i]


@njit(cache=True, nogil=True, **NO_RC)
def step_verlet(ub, vb, acc, h, P, f, f2, w):
    """Velocity Verlet (acc = a(ub) in; a of the new state out)."""
    n = ub.shape[0]
    h2 = 0.5 * h
    for i in range(n):
        vb[i] += h2 * acc[i]
        ub[i] += h * vb[i]
    accel(ub, P, f, f2, acc)
    for i in range(n):
        vb[i] += h2 * acc[i]


@njit(cache=True, nogil=True, **NO_RC)
def step(scheme, ub, vb, acc, h, P, f, f2, w):
    """One step of scheme id ``scheme`` (see ``SCHEMES``)."""
    if scheme == 0:
        step_rk4(ub, vb, acc, h, P, f, f2, w)
    elif scheme == 1:
        step_rkn4(ub, vb, acc, h, P, f, f2, w)
    elif scheme == 2:
        step_bm6(ub, vb, acc, h, P, f, f2, w)
    else:
        step_verlet(ub, vb, acc, h, P, f, f2, w)
