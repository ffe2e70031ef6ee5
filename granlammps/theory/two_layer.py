"""Two-layer model of an oblique impact on the 2D hexagonal packing (SPEC.md §4, (4.21)-(4.30)).

Two periodic rows of equal spheres; the upper row moves at v_p0 at angle
theta to the rows.  u = u1 - u2 (along the rows, x), v = v1 - v2 (normal,
positive = compression); non-dimensional: lengths / R, time / beta,
beta = (m/(K sqrt R))^{1/2} (:func:`granlammps.theory.planar.time_scale`).

(4.24) ü = 2^{-3/2}[<-u+√3v>^{3/2} - <u+√3v>^{3/2}],
       v̈ = -√3 2^{-3/2}[<-u+√3v>^{3/2} + <u+√3v>^{3/2}]   (<a> = max(a, 0))
(4.27) ü ≈ -(3^{5/4}/2^{3/2}) u √v,  v̈ ≈ -(3^{5/4}/2^{3/2})(2 v^{3/2} + u²/(4 √v))  (√3 v >> u)
(4.28) u = v = 0, u̇ = v_p0 cos θ, v̇ = v_p0 sin θ.

Integration stops when the contacts separate (both overlaps back to zero for
(4.24); v back to zero for (4.27), stopped at v = 1e-10 of the overlap scale
where u²/√v is singular): the source does not say, this is our reading.  (4.24) conserves E = (u̇² + v̇²)/2 + 2 V, V = (2/5)(<-u+√3v>/2)^{5/2} + (2/5)(<u+√3v>/2)^{5/2}.

Iteration (4.29, 4.30): equal masses, so u̇1 + u̇2 = u̇2_{i-1} (momentum) and
u̇1 - u̇2 = u̇_final give u̇2_i = (u̇2_{i-1} - u̇_final)/2, q_i = u̇2_i/u̇2_{i-1},
r_i = -ln(q_i)/(√3 R) [1/m].  ``normal`` chooses v̇(0) of later iterations:
"kept" (v_p0 sin θ every time) or "rescaled" (v̇(0) = u̇2_{i-1} tan θ, the
direction θ kept).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from granlammps.errors import require

SQRT3 = math.sqrt(3.0)
C427 = 3**1.25 / 2**1.5
MODELS = ("4.24", "4.27")
NORMAL_READINGS = ("kept", "rescaled")


def rhs_424(t, y):
    """(4.24): y = (u, v, u̇, v̇) -> dy/dt."""
    u, v, du, dv = y
    a = max(-u + SQRT3 * v, 0.0) ** 1.5
    b = max(u + SQRT3 * v, 0.0) ** 1.5
    return [du, dv, 2**-1.5 * (a - b), -SQRT3 * 2**-1.5 * (a + b)]


def rhs_427(t, y):
    """(4.27), second-order expansion for √3 v >> u; zero force for v <= 0."""
    u, v, du, dv = y
    if v <= 0.0:
        return [du, dv, 0.0, 0.0]
    s = math.sqrt(v)
    return [du, dv, -C427 * u * s, -C427 * (2 * v * s + 0.25 * u * u / s)]


def energy_424(y) -> np.ndarray:
    """Conserved energy of (4.24) for states y (4, ...) (non-dimensional)."""
    u, v, du, dv = np.asarray(y, float)
    a = np.maximum(-u + SQRT3 * v, 0.0) / 2
    b = np.maximum(u + SQRT3 * v, 0.0) / 2
    return 0.5 * (du**2 + dv**2) + 0.8 * (a**2.5 + b**2.5)


@dataclass(frozen=True)
class Collision:
    """One two-layer collision: time (n,), states (4, n), final relative x-velocity u̇_final."""

    t: np.ndarray
    y: np.ndarray
    du_final: float
    dv_final: float
    t_separation: float


def collide(du0: float, dv0: float, model: str = "4.24", rtol: float = 1e-11, n_out: int = 400,
            t_out=None) -> Collision:
    """Integrate (4.24) or (4.27) from (4.28) with u̇(0) = ``du0``, v̇(0) = ``dv0`` (non-dimensional) to separation.

    States are returned at ``n_out`` even times, or at the times ``t_out`` that precede the separation.
    """
    require(model in MODELS, "model", f"one of {MODELS}", model)
    require(dv0 > 0, "dv0", "> 0 (the layers must approach)", dv0)
    rhs = rhs_424 if model == "4.24" else rhs_427
    # scale: overlap ~ (dv0^2)^{2/5}, time ~ overlap / dv0
    delta = dv0**0.8
    t_end = 50 * delta / dv0
    if model == "4.24":
        def sep(t, y):
            return SQRT3 * y[1] + abs(y[0]) if t > 1e-6 * t_end else 1.0
    else:
        def sep(t, y):  # v^{-1/2} is singular at v = 0: stop at v = 1e-10 delta (changes u̇ by < 1e-12)
            return y[1] - 1e-10 * delta if t > 1e-6 * t_end else 1.0
    sep.terminal, sep.direction = True, -1
    sol = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0, du0, dv0], method="DOP853", rtol=rtol,
                    atol=1e-13 * delta, events=sep, dense_output=True)
    require(sol.status == 1, "two-layer ODE", "contacts separating within the integration time", sol.message)
    ts = float(sol.t_events[0][0])
    ye = sol.y_events[0][0]
    t = np.linspace(0.0, ts, n_out) if t_out is None else np.asarray(t_out, float)[np.asarray(t_out) <= ts]
    return Collision(t, sol.sol(t), float(ye[2]), float(ye[3]), ts)


def iterate(v_p0: float, theta_deg: float, R: float, n_iter: int = 3, model: str = "4.24",
            normal: str = "kept", collide_fn=None) -> dict:
    """q_i and r_i [1/m] of (4.29, 4.30) for ``n_iter`` iterations (``v_p0`` non-dimensional, R [m]).

    ``collide_fn(du0, dv0) -> du_final`` replaces the ODE (e.g. a LAMMPS two-layer run,
    in the same velocity units as ``v_p0``).
    """
    require(0.0 < theta_deg < 90.0, "theta_deg", "in (0, 90) degrees (theta = 90 has no shear to decay)", theta_deg)
    require(normal in NORMAL_READINGS, "normal", f"one of {NORMAL_READINGS}", normal)
    th = math.radians(theta_deg)
    u2_prev = v_p0 * math.cos(th)
    q, r, u2 = [], [], [u2_prev]
    for _ in range(int(n_iter)):
        dv0 = v_p0 * math.sin(th) if normal == "kept" else u2_prev * math.tan(th)
        du_final = collide_fn(u2_prev, dv0) if collide_fn else collide(u2_prev, dv0, model).du_final
        u2_new = 0.5 * (u2_prev - du_final)
        q.append(u2_new / u2_prev)
        r.append(-math.log(q[-1]) / (SQRT3 * R))
        u2.append(u2_new)
        u2_prev = u2_new
    return {"q": q, "r_per_m": r, "u2": u2}
