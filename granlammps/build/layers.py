"""Layer geometry of planar (laterally periodic) packings, for their 1D equivalents.

Measured from the generated positions and contacts, never typed in.  Under a
normal planar impact every sphere of a layer moves alike along the axis; a
contact between layers l and l + s at angle phi to the axis then compresses
by cos(phi) (u_l - u_{l+s}) and pushes along the axis with cos(phi) of its
force, so the layer chain carries f = n_c cos(phi)^{5/2} times the Hertz
force of one contact (SPEC.md §4, (4.3)-(4.6)); for equal spheres
cos(phi) = h / (2R).

Closed forms (checked by the tests):
* hexagonal_2d: n_c = 2, h = sqrt(3) R;
* fcc, hcp:     n_c = 3, h = 2 sqrt(2/3) R;
* bcc (001):    n_c = 4, h = 2R / sqrt(3);
* square_intruder_2d (planar): big-big layers (l, l+2): n_c = 1, h = 2 R_b,
  cos phi = 1; big -> next intruder layer: n_c = 2, h = R_b,
  cos phi = R_b / (R_b + R_s) = 1/sqrt(2); intruder -> next big layer: the same.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granlammps.errors import require
from granlammps.build.packings import Packing

_TOL = 1e-9


@dataclass(frozen=True)
class LayerLink:
    """Contacts from a layer of ``upper_kind`` to the layer ``step`` deeper, of ``lower_kind``.

    ``n_c``: contacts per sphere of the upper layer; ``h``: axial spacing of the
    two layers (m); ``cos_phi``: cosine of the contact angle to the axis
    (= h / (R_upper + R_lower)); ``f = n_c cos_phi^{5/2}``.
    """

    step: int
    upper_kind: int
    lower_kind: int
    n_c: int
    h: float
    cos_phi: float

    @property
    def f(self) -> float:
        return self.n_c * self.cos_phi**2.5


@dataclass(frozen=True)
class LayerGeometry:
    """Geometry of adjacent big-sphere (kind 0) layers, plus every inter-layer link.

    ``R``: radius of kind 0 (m); ``h``: spacing of adjacent big layers (m);
    ``n_c``: contacts a big sphere has with the next big layer;
    ``cos_phi = h / (2R)``; ``f = n_c (h / 2R)^{5/2}``; ``links``: all
    :class:`LayerLink` (for the square packing with intruders, what the dimer
    reduction needs: big->intruder, intruder->big at step 1, big->big at step 2).
    """

    lattice: str
    axis: int
    R: float
    h: float
    n_c: int
    cos_phi: float
    f: float
    links: tuple[LayerLink, ...]

    @property
    def h_bar(self) -> float:
        """h / (2R)."""
        return self.h / (2 * self.R)

    def link(self, step: int, upper_kind: int, lower_kind: int) -> LayerLink:
        """The link with these keys (KeyError if the packing has none)."""
        for link in self.links:
            if (link.step, link.upper_kind, link.lower_kind) == (step, upper_kind, lower_kind):
                return link
        raise KeyError((step, upper_kind, lower_kind))


def _uniform(values: np.ndarray, what: str) -> float:
    """The common value of ``values``; refuse a packing whose layers differ."""
    scale = max(float(np.abs(values).max()), 1e-300)
    require(np.ptp(values) <= _TOL * scale, "packing",
            f"laterally uniform layers (one {what} for every layer)")
    return float(values[0])


def _layer_kinds(packing: Packing) -> np.ndarray:
    kinds = np.full(packing.n_layers, -1)
    kinds[packing.layers] = packing.kinds
    mixed = np.bincount(packing.layers, weights=(packing.kinds != kinds[packing.layers]))
    require(not mixed.any(), "packing", "layers of one sphere kind each")
    return kinds


def _check_planar(packing: Packing) -> None:
    x = packing.positions
    lateral = [d for d in range(3) if d != packing.axis and np.ptp(x[:, d]) > 0]
    require(all(packing.periodic[d] for d in lateral), "packing",
            "periodic in every lateral direction (a planar packing)", packing.periodic)


def _link(packing, i, j, d, centre, layer_kinds, step, ku, kl) -> LayerLink:
    """Measure the link (step, ku, kl) from contacts i (upper) -> j (lower) with branch d."""
    upper = np.flatnonzero((np.arange(packing.n_layers) + step < packing.n_layers)
                           & (layer_kinds == ku)
                           & (np.roll(layer_kinds, -step) == kl))
    per_sphere = np.bincount(i, minlength=packing.n)[np.isin(packing.layers, upper)]
    n_c = int(round(_uniform(per_sphere.astype(float), f"contact count (step {step})")))
    h = _uniform(centre[upper] - centre[upper + step], f"spacing (step {step})")
    cos_phi = _uniform(np.abs(d[:, packing.axis]) / np.linalg.norm(d, axis=1),
                       f"contact angle (step {step})")
    return LayerLink(int(step), int(ku), int(kl), n_c, abs(h), cos_phi)


def layer_geometry(packing: Packing) -> LayerGeometry:
    """Measure h, n_c, cos(phi), f and all inter-layer links of a planar packing (or a chain)."""
    _check_planar(packing)
    layer_kinds = _layer_kinds(packing)
    big_layers = np.flatnonzero(layer_kinds == 0)
    require(big_layers.size >= 2, "packing", "at least 2 big-sphere layers", big_layers.size)
    axis = packing.axis
    centre = (np.bincount(packing.layers, weights=packing.positions[:, axis])
              / np.bincount(packing.layers))

    i, j, shift = packing.contacts()
    swap = packing.layers[i] > packing.layers[j]
    i, j = np.where(swap, j, i), np.where(swap, i, j)
    d = (packing.positions[j] + np.where(swap[:, None], -shift, shift) - packing.positions[i])
    step = packing.layers[j] - packing.layers[i]
    keys = np.stack([step, packing.kinds[i], packing.kinds[j]], axis=1)
    links = []
    for key in np.unique(keys[step > 0], axis=0):
        sel = np.all(keys == key, axis=1)
        links.append(_link(packing, i[sel], j[sel], d[sel], centre, layer_kinds, *key))

    big_step = int(np.diff(big_layers)[0])
    main = next((link for link in links if (link.step, link.upper_kind, link.lower_kind)
                 == (big_step, 0, 0)), None)
    require(main is not None, "packing", "big spheres touching the next big layer")
    R = float(packing.radii[packing.kinds == 0][0])
    require(abs(main.cos_phi - main.h / (2 * R)) <= 1e-9, "packing",
            "big-big contacts at cos(phi) = h/(2R)")
    # cos(phi) as measured on the contacts (equal to h/(2R) to 1e-9, and never above 1)
    return LayerGeometry(packing.lattice, axis, R, main.h, main.n_c, main.cos_phi, main.f,
                         tuple(links))
