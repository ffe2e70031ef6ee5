"""Packings: self-checks, contact counts, periodic closure, layers, 1D-equivalent geometry."""

import dataclasses
import math
import time

import numpy as np
import pytest

from granlammps.build import packings as P
from granlammps.errors import ScenarioError
from granlammps.build.layers import layer_geometry
from granlammps.build.randomness import densities_from_mass_factors, random_factors, realization_rngs

R = 5e-3

# (generator, kwargs, expected interior coordination per kind)
CASES = [
    (P.chain, dict(n=12), (2,)),
    (P.square_intruder_2d, dict(n=6), (8, 4)),
    (P.square_intruder_2d, dict(n=5, mode="planar", nx=1), (8, 4)),
    (P.square_intruder_2d, dict(n=5, mode="planar", nx=3), (8, 4)),
    (P.hexagonal_2d, dict(n_layers=7, nx=1), (6,)),
    (P.hexagonal_2d, dict(n_layers=8, nx=3), (6,)),
    (P.fcc, dict(n_layers=8, nx=1, ny=1), (12,)),
    (P.fcc, dict(n_layers=7, nx=3, ny=2), (12,)),
    (P.hcp, dict(n_layers=7, nx=1, ny=1), (12,)),
    (P.hcp, dict(n_layers=6, nx=2, ny=3), (12,)),
    (P.bcc, dict(n_layers=7, nx=1, ny=1), (8,)),
    (P.bcc, dict(n_layers=6, nx=3, ny=2), (8,)),
]
IDS = [f"{g.__name__}-{'-'.join(f'{k}{v}' for k, v in kw.items())}" for g, kw, _ in CASES]


@pytest.mark.parametrize("gen, kw, coordination", CASES, ids=IDS)
def test_generated_packing_is_exact_and_fully_coordinated(gen, kw, coordination):
    p = gen(**kw)
    i, j, shift = p.contacts()
    dist = np.linalg.norm(p.positions[j] + shift - p.positions[i], axis=1)
    rsum = p.radii[i] + p.radii[j]
    assert np.allclose(dist, rsum, rtol=1e-12, atol=0)  # zero precompression
    # nobody closer than touching, among all near pairs
    ii, jj, _, d_all = P.near_pairs(p, 2.5 * p.radii.max())
    assert np.all(d_all >= (p.radii[ii] + p.radii[jj]) * (1 - 1e-12))
    counts = P.contact_counts(p)
    interior = P.interior_mask(p)
    assert interior.sum() >= 3
    assert np.array_equal(counts[interior], np.asarray(coordination)[p.kinds[interior]])
    assert np.all(counts <= np.asarray(coordination)[p.kinds])
    # centres inside the box in periodic directions, whole spheres in the others
    per = np.array(p.periodic)
    reach = np.where(per, 0.0, p.radii[:, None])
    assert np.all(p.positions - reach >= p.box_lo) and np.all(p.positions + reach <= p.box_hi)
    assert np.all(p.positions[:, per] < p.box_hi[per])


@pytest.mark.parametrize("gen, kw", [(P.hexagonal_2d, dict(n_layers=6, nx=1)),
                                     (P.fcc, dict(n_layers=6, nx=1, ny=1)),
                                     (P.hcp, dict(n_layers=6, nx=2, ny=1)),
                                     (P.bcc, dict(n_layers=6, nx=1, ny=2)),
                                     (P.square_intruder_2d, dict(n=4, mode="planar", nx=1))])
def test_periodic_images_close_up(gen, kw):
    p = gen(**kw)
    per = np.array(p.periodic)
    periods = p.box_length[per] / p.cell[per]
    assert np.allclose(periods, np.round(periods), rtol=0, atol=1e-12)
    i, j, shift = p.contacts()
    assert np.any(shift[:, per] != 0)  # contacts across the periodic boundary exist
    # every sphere of a layer away from the free ends has the full count, whatever x, y
    counts = P.contact_counts(p)
    middle = (p.layers >= 2) & (p.layers <= p.n_layers - 3)
    full = {"hexagonal_2d": (6,), "fcc": (12,), "hcp": (12,), "bcc": (8,),
            "square_intruder_2d": (8, 4)}[p.lattice]
    assert np.array_equal(counts[middle], np.asarray(full)[p.kinds[middle]])


def test_square_big_sphere_touches_its_periodic_neighbour_at_2R():
    p = P.square_intruder_2d(3, R_b=R, mode="planar", nx=1)
    assert p.box_length[0] == pytest.approx(2 * R, rel=1e-15)
    i, j, shift = p.contacts()
    self_contacts = (i == j)
    assert np.all(p.kinds[i[self_contacts]] == 0)
    assert np.allclose(np.abs(shift[self_contacts, 0]), 2 * R, rtol=1e-15)
    assert self_contacts.sum() == 3  # one per big sphere (each with its own image)


def test_square_point_mode_counts_centre_and_layers():
    n = 6
    p = P.square_intruder_2d(n, R_b=R)
    assert (p.kinds == 0).sum() == n * n and (p.kinds == 1).sum() == (n - 1) ** 2
    assert np.allclose(p.radii[p.kinds == 1], (math.sqrt(2) - 1) * R, rtol=1e-15)
    k, bigs = P.central_intruder(p)
    assert p.kinds[k] == 1 and np.all(p.positions[k] == 0)
    assert np.allclose(p.positions[bigs, :2], R * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]),
                       rtol=1e-14)
    assert np.all(p.periodic == (False, False, False))
    assert np.allclose(p.box_lo[:2], -p.box_hi[:2])
    # layers: 0 at the top (largest y), big rows even, intruder rows odd
    assert p.n_layers == 2 * n - 1
    assert np.all(p.kinds == p.layers % 2)
    assert np.isclose(p.positions[p.layers == 0, 1].min(), p.positions[:, 1].max())


@pytest.mark.parametrize("p", [P.hexagonal_2d(5), P.fcc(5), P.bcc(5),
                               P.square_intruder_2d(3, mode="planar")], ids=lambda p: p.lattice)
def test_layer_zero_is_on_top_and_depth_increases(p):
    depth = -p.positions[:, p.axis]
    for layer in range(p.n_layers - 1):
        assert depth[p.layers == layer].max() < depth[p.layers == layer + 1].min()
    assert p.direction == -1 and p.propagation[p.axis] == -1


def test_chain_convention_and_per_bead_radii():
    p = P.chain(5, R=R)
    assert p.positions[0, 0] == R and p.direction == 1 and p.axis == 0
    assert np.array_equal(p.layers, np.arange(5))
    radii = np.array([5e-3, 3e-3, 7e-3, 4e-3, 6e-3, 5e-3])
    q = P.chain(radii=radii)
    gaps = np.diff(q.positions[:, 0]) - (radii[:-1] + radii[1:])
    assert np.all(np.abs(gaps) < 1e-15)
    assert q.box_hi[0] == pytest.approx(2 * radii.sum(), rel=1e-15)


@pytest.mark.parametrize("gen, kw", [(P.hexagonal_2d, dict(n_layers=5)), (P.fcc, dict(n_layers=7)),
                                     (P.square_intruder_2d, dict(n=3, mode="planar"))])
def test_self_check_rejects_broken_packings(gen, kw):
    p = gen(**kw)
    coord = {"hexagonal_2d": (6,), "fcc": (12,), "square_intruder_2d": (8, 4)}[p.lattice]
    P.check(p, coord)
    moved = p.positions.copy()
    moved[0, 0] += 0.01 * R
    with pytest.raises(RuntimeError, match="overlap"):
        P.check(dataclasses.replace(p, positions=moved), coord)
    wider = p.box_hi.copy()
    wider[0] += 0.5 * p.cell[0]  # images no longer close up
    with pytest.raises(RuntimeError):
        P.check(dataclasses.replace(p, box_hi=wider), coord)
    with pytest.raises(RuntimeError, match="contact count"):
        P.check(p, tuple(c + 1 for c in coord))


EXPECTED_GEOMETRY = {  # lattice: (n_c, h / R)
    "hexagonal_2d": (2, math.sqrt(3)),
    "fcc": (3, 2 * math.sqrt(2 / 3)),
    "hcp": (3, 2 * math.sqrt(2 / 3)),
    "bcc": (4, 2 / math.sqrt(3)),
    "chain": (1, 2.0),
}


@pytest.mark.parametrize("p", [P.hexagonal_2d(6, nx=1), P.fcc(7), P.hcp(6, nx=1, ny=1),
                               P.bcc(6), P.chain(6)], ids=lambda p: p.lattice)
def test_layer_geometry_matches_closed_forms(p):
    g = layer_geometry(p)
    n_c, h_over_R = EXPECTED_GEOMETRY[p.lattice]
    assert g.n_c == n_c
    assert g.h == pytest.approx(h_over_R * R, rel=1e-12)
    assert g.cos_phi == pytest.approx(h_over_R / 2, rel=1e-12)
    assert g.f == pytest.approx(n_c * (h_over_R / 2) ** 2.5, rel=1e-12)
    assert len(g.links) == 1 and g.links[0].cos_phi == pytest.approx(g.cos_phi, rel=1e-12)


def test_hexagonal_f_is_the_thesis_value():
    assert layer_geometry(P.hexagonal_2d(5)).f == pytest.approx(
        math.sqrt(3) * (math.sqrt(3) / 2) ** 1.5, rel=1e-12)


def test_square_planar_layer_geometry_for_the_dimer():
    g = layer_geometry(P.square_intruder_2d(5, R_b=R, mode="planar", nx=2))
    assert g.h == pytest.approx(2 * R, rel=1e-12) and g.n_c == 1 and g.f == pytest.approx(1.0)
    bs, sb, bb = g.link(1, 0, 1), g.link(1, 1, 0), g.link(2, 0, 0)
    assert bs.n_c == 2 and sb.n_c == 2 and bb.n_c == 1
    assert bs.h == pytest.approx(R, rel=1e-12) and bb.h == pytest.approx(2 * R, rel=1e-12)
    # cos(phi) = h_bs / (R_b + R_s) = 1/sqrt(2): the (R1/(R1+R2))^{3/2} sqrt(2) factor of (5.1)
    assert bs.cos_phi == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert bs.f == pytest.approx(math.sqrt(2) * 2 ** -0.75, rel=1e-12)
    assert bb.cos_phi == pytest.approx(1.0, rel=1e-12)


def test_layer_geometry_refuses_point_mode():
    with pytest.raises(ScenarioError, match="packing"):
        layer_geometry(P.square_intruder_2d(4))


@pytest.mark.parametrize("call, field", [
    (lambda: P.fcc(-3), "n_layers"),
    (lambda: P.fcc(0), "n_layers"),
    (lambda: P.hexagonal_2d(4, R=-1e-3), "R"),
    (lambda: P.bcc(4, R=0.0), "R"),
    (lambda: P.hcp(4, nx=0), "nx"),
    (lambda: P.square_intruder_2d(1), "n"),
    (lambda: P.square_intruder_2d(4, R_b=float("nan")), "R_b"),
    (lambda: P.square_intruder_2d(4, mode="line"), "mode"),
    (lambda: P.chain(radii=[5e-3, -1e-3]), "radii"),
    (lambda: P.make_packing("diamond", n_layers=3), "lattice"),
    (lambda: P.make_packing("fcc", n_layers=3, nz=2), "fcc.nz"),
])
def test_refused_inputs_name_the_field(call, field):
    with pytest.raises(ScenarioError, match=field):
        call()


def test_registry_builds_every_lattice():
    assert set(P.PACKINGS) == {"chain", "square_intruder_2d", "hexagonal_2d", "fcc", "hcp", "bcc"}
    p = P.make_packing("hcp", n_layers=4, R=2e-3)
    assert p.lattice == "hcp" and np.allclose(p.radii, 2e-3)


def test_large_point_packing_with_random_masses_is_fast():
    start = time.perf_counter()
    p = P.square_intruder_2d(200, mode="point")
    rho = densities_from_mass_factors(7850.0, random_factors(realization_rngs(1, 1)[0], p.n, 0.6))
    elapsed = time.perf_counter() - start
    assert p.n == 200 * 200 + 199 * 199 and rho.shape == (p.n,)
    assert elapsed < 3.0, f"generation took {elapsed:.2f} s"
