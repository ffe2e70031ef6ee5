"""Rules of the oblique-impact study on the 2D hexagonal packing (SPEC.md §4, Figs. 4.4-4.10).

Fixed, stated rules on per-layer arrays (layer 0 = the struck layer):

* :func:`equal_from`: from which layer pair the two contact classes I, II carry equal peaks;
* :func:`shear_regimes` and :func:`fit_r1`: regimes of the peak x-velocity against depth;
* :func:`shear_profile`: both applied to a run's layer velocities;
* :func:`initial_directions`: the direction in which each layer starts to move.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: relative difference under which the peaks of contacts I and II count as equal
EQUAL_TOL = 0.05
#: fraction of a layer's maximum speed at which its initial direction is read
ALPHA_ONSET = 0.01
#: shear_regimes: a slope shrinking below DROP x the previous one starts a regime; one growing beyond
#: ACCEL x ends the analysed range; regimes shorter than MIN_LEN layers merge into the next
DROP, ACCEL, MIN_LEN = 0.8, 1.25, 3


def equal_from(peak_I, peak_II, tol: float = EQUAL_TOL) -> int:
    """First pair index l from which |I - II| / max(I, II) <= ``tol`` for every deeper pair."""
    d = np.abs(np.asarray(peak_I) - np.asarray(peak_II)) / np.maximum(peak_I, peak_II)
    bad = np.flatnonzero(d > tol)
    return int(bad[-1] + 1) if bad.size else 0


def shear_regimes(peaks, drop: float = DROP, accel: float = ACCEL, min_len: int = MIN_LEN) -> dict:
    """Regimes of the peak x-velocity p_l against layer l (Figs. 4.5, 4.6), by a fixed rule.

    rho_l = p_{l+1}/p_l; rho_ref = median(rho_1..rho_3) (layer 0's peak is the
    imposed velocity, not a pulse); threshold = (1 + rho_ref)/2.
    * R1 (exponential): layers 1 .. e, e the first layer with rho_e > threshold.
    * Linear regimes from layer e + 1, with slopes D_l = p_{l+1} - p_l: a new regime
      starts at layer l when |D_l| < ``drop`` |D_{l-1}| (the decay slows abruptly:
      a slower secondary wave takes over); a start less than ``min_len`` layers
      after the previous one replaces it (a transition spread over two layers);
    * the analysed range ends at the first layer l with D_l >= 0 or
      |D_l| > ``accel`` |D_{l-1}| (the decay speeds up again: the secondary waves
      have not reached that depth within the run).
    Returns {"r1": (1, e), "starts": [first layer of each linear regime], "end": last layer}.
    """
    p = np.asarray(peaks, float)
    rho = p[1:] / np.where(p[:-1] > 0, p[:-1], np.inf)
    ref = float(np.median(rho[1:4]))
    thr = 0.5 * (1.0 + ref)
    above = np.flatnonzero(rho[1:] > thr) + 1
    if above.size == 0:
        return {"r1": (1, len(p) - 1), "starts": [], "end": len(p) - 1, "rho_ref": ref}
    e = int(above[0])
    d = np.diff(p)
    starts, end = [e + 1], len(p) - 1
    for l in range(e + 2, len(d)):
        if d[l] >= 0 or abs(d[l]) > accel * abs(d[l - 1]):
            end = l
            break
        if abs(d[l]) < drop * abs(d[l - 1]):
            if l - starts[-1] < min_len:
                starts[-1] = l
            else:
                starts.append(l)
    return {"r1": (1, e), "starts": starts, "end": end, "rho_ref": ref}


def fit_r1(peaks, h: float, r1) -> float:
    """Decay rate r [1/m] of p ~ exp(-r d) over layers r1 = (first, last), depth d = layer * h [m]."""
    lay = np.arange(r1[0], r1[1] + 1)
    return float(-np.polyfit(lay * h, np.log(np.asarray(peaks)[lay]), 1)[0])


@dataclass(frozen=True)
class ShearProfile:
    """Peak x-velocity per layer [m/s], its regimes (:func:`shear_regimes`), the R1 decay rate [1/m]
    and the layer spacing h [m] it was measured with."""

    peaks: np.ndarray
    regimes: dict
    r1_rate: float
    h: float


def shear_profile(layer_velocity: np.ndarray, h: float) -> ShearProfile:
    """:class:`ShearProfile` of a run's ``layer_velocity`` (T, L, 3) [m/s], layers ``h`` [m] apart."""
    peaks = np.asarray(layer_velocity)[:, :, 0].max(axis=0)
    reg = shear_regimes(peaks)
    return ShearProfile(peaks, reg, fit_r1(peaks, h, reg["r1"]), h)


def initial_directions(layer_velocity: np.ndarray, onset: float = ALPHA_ONSET) -> np.ndarray:
    """alpha [deg] per layer: angle to the layer (90 = along propagation -y) of the layer velocity
    at the first sample its speed reaches ``onset`` of its maximum (the initial acceleration's direction)."""
    lv = np.asarray(layer_velocity, float)
    sp = np.linalg.norm(lv, axis=2)
    k = np.argmax(sp >= onset * sp.max(axis=0), axis=0)
    v = lv[k, np.arange(lv.shape[1])]
    return np.degrees(np.arctan2(-v[:, 1], v[:, 0]))
