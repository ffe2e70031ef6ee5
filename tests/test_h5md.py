"""H5MD trajectories: the layout of H5MD 1.1, opened by MDAnalysis' H5MD reader alone, equal to the result."""
import warnings

import h5py
import numpy as np
import pytest

import granlammps as g
from granlammps.build import packings
from granlammps.errors import ScenarioError
from granlammps.h5md import write_h5md
from granlammps.observe import Every, ForceSnapshot, ParticleVelocity, Snapshot
from granlammps.scene.packing import Impact, PackingScene

N, EVERY = 20, 200


def _scene(observers=(Snapshot(Every(EVERY)), ForceSnapshot(Every(EVERY)))):
    # 20 steel beads (R = 5 mm) struck at 1 m/s, 4000 steps of 50 ns: the wave crosses ~9 beads
    return g.ChainScene.uniform(N, radius=5e-3, impact_velocity=1.0, duration=2e-4, dt=5e-8, observers=observers)


@pytest.fixture(scope="module")
def chain_run():
    scene = _scene()
    return scene, g.run(scene, "chain")


def _universe(path, **kw):
    import MDAnalysis as mda

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # minimal topology: no names or types to guess masses from
        return mda.Universe(str(path), **kw)


def test_mdanalysis_opens_it_alone_with_the_positions_and_times_of_the_result(chain_run, tmp_path):
    scene, res = chain_run
    path = write_h5md(tmp_path / "chain.h5md", res, scene)
    x = scene.positions + res["u_history"][0]  # (T, N) m
    u = _universe(path)
    assert u.atoms.n_atoms == N and u.trajectory.n_frames == len(res["time"]) == 21
    assert u.trajectory.units == {"time": "s", "length": "nm", "velocity": "m/s", "force": None}
    for ts in u.trajectory:
        k = ts.frame
        # MDAnalysis converts to Angstrom and ps and holds float32: measured 8.7e-8 relative (positions),
        # 6.6e-10 Angstrom/ps (velocities of ~1e-2 Angstrom/ps)
        assert ts.time == pytest.approx(res["time"][k] * 1e12, rel=1e-12)
        assert np.allclose(ts.positions[:, 0], x[k] * 1e10, rtol=1e-6, atol=0)
        assert np.all(ts.positions[:, 1:] == 0)
        assert np.allclose(ts.velocities[:, 0], res["v_history"][0, k] * 1e-2, rtol=0, atol=7e-9)
        assert ts.dimensions[0] == pytest.approx((scene.positions[-1] - scene.positions[0] + 4 * 5e-3) * 1e10)
    # as written (nm, s, m/s), through the reader itself: MDAnalysis 2.11's Universe(path, convert_units=False)
    # hands the option to its minimal topology parser, which refuses it
    from MDAnalysis.coordinates.H5MD import H5MDReader

    raw = H5MDReader(str(path), convert_units=False)
    ts = raw[len(raw) - 1]
    assert np.allclose(ts.positions[:, 0], x[-1] * 1e9, rtol=5e-7, atol=0)  # float32: measured 5.5e-8
    assert ts.time == pytest.approx(res["time"][-1], rel=1e-12)
    raw.close()


def test_layout_is_h5md_1_1_and_values_are_exact(chain_run, tmp_path):
    scene, res = chain_run
    path = write_h5md(tmp_path / "chain.h5md", res, scene, length_unit="m")
    assert [p.name for p in tmp_path.iterdir()] == ["chain.h5md"]  # written atomically: no temporary left
    with h5py.File(path, "r") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1]
        assert f["h5md/creator"].attrs["name"] == "granlammps" and f["h5md/author"].attrs["name"]
        t = f["particles/trajectory"]
        assert t["box"].attrs["dimension"] == 3 and [b.decode() for b in t["box"].attrs["boundary"]] == ["none"] * 3
        assert t["position/value"].attrs["unit"] == "m" and t["velocity/value"].attrs["unit"] == "m s-1"
        assert t["position/time"].attrs["unit"] == "s"
        assert t["velocity/step"] == t["position/step"]  # hard links, as H5MD allows
        assert np.array_equal(t["position/step"][()], np.arange(21) * EVERY)
        assert np.array_equal(t["position/value"][:, :, 0], scene.positions + res["u_history"][0])  # float64
        assert np.array_equal(t["velocity/value"][:, :, 0], res["v_history"][0])
        assert np.array_equal(t["total_compressive_force/value"][()], res["force_snapshot"][0])
        assert t["total_compressive_force/value"].attrs["unit"] == "N"
        assert np.allclose(t["mass"][()], scene.masses) and np.allclose(t["radius"][()], scene.radii)


def test_lammps_trajectory_matches_the_chain_engine(chain_run, tmp_path):
    # the LAMMPS positions come from its dump's unwrapped displacements (compute displace/atom)
    scene, res = chain_run
    lmp = g.run(_scene((Snapshot(Every(EVERY)),)), "lammps")
    paths = [write_h5md(tmp_path / f"{e}.h5md", r, scene) for e, r in (("chain", res), ("lammps", lmp))]
    xc, xl = (h5py.File(p, "r")["particles/trajectory/position/value"][:, :, 0] * 1e-9 for p in paths)
    u_max = np.max(np.abs(res["u_history"][0]))
    assert np.max(np.abs(xl - xc)) / u_max < 1e-4  # RK4 vs velocity Verlet at dt = 50 ns: measured 7.9e-6


def test_refusals_name_the_field(chain_run, tmp_path):
    scene, res = chain_run
    no_snap = _scene((ParticleVelocity(Every(EVERY), particles=(0,)),))
    with pytest.raises(ScenarioError, match="observe.snapshot"):
        write_h5md(tmp_path / "x.h5md", g.run(no_snap, "chain"), no_snap)
    with pytest.raises(ScenarioError, match="length_unit"):
        write_h5md(tmp_path / "x.h5md", res, scene, length_unit="mm")
    pk = PackingScene.timed(packings.hexagonal_2d(6), Impact("planar", 1.0), duration=1e-5, dt=5e-8,
                            observers=(Snapshot(Every(EVERY)),))
    with pytest.raises(ScenarioError, match="scene: must be a chain scene"):
        write_h5md(tmp_path / "x.h5md", res, pk)
    assert not list(tmp_path.iterdir())


def test_a_packing_run_in_lammps_gives_its_3d_trajectory(tmp_path, capsys):
    # a hexagonal 2D packing (periodic across, 12 layers x 2) struck at 1 m/s, through the CLI's --h5md
    from granlammps.cli import main

    scene = tmp_path / "hex.toml"
    scene.write_text('name = "hex"\n[packing]\nlattice = "hexagonal_2d"\nn_layers = 12\nR = 5.0e-3\nnx = 2\n'
                     '[impact]\nkind = "planar"\nspeed_m_per_s = 1.0\ntheta_deg = 90.0\n[materials]\nbig = "steel"\n'
                     '[time]\nduration_s = 4e-5\ndt_s = 5e-8\n[[observe]]\nkind = "snapshot"\nevery = 100\n')
    assert main(["run", str(scene), "--engine", "lammps", "--out", str(tmp_path), "--h5md", "--quiet"]) == 0
    assert "trajectory (H5MD" in capsys.readouterr().out
    res = g.load_results(tmp_path / "hex.lammps.h5")["result"]
    u = _universe(tmp_path / "hex.lammps.h5md")  # MDAnalysis' units: Angstrom, ps
    assert u.atoms.n_atoms == res["u_history"].shape[2] and len(u.trajectory) == res["u_history"].shape[1]
    axis = g.load_scene(scene).packing.axis  # y: the impact travels along -y
    x0 = None
    for k, ts in enumerate(u.trajectory):
        assert ts.time == pytest.approx(k * 100 * 5e-8 * 1e12, rel=1e-9)  # ps
        x = ts.positions.astype(float) * 1e-10
        x0 = x if x0 is None else x0
        # the displacement along the impact axis is the result's u_history (float32 positions: ~1e-7 m of 0.1 m)
        assert np.max(np.abs((x - x0)[:, axis] - (res["u_history"][0, k] - res["u_history"][0, 0]))) < 2e-8
    assert np.ptp(res["u_history"][0, -1]) > 1e-7  # the wave has moved spheres: the check above is not vacuous
    with h5py.File(tmp_path / "hex.lammps.h5md") as h5:
        assert list(h5["particles/trajectory/box"].attrs["boundary"]) == [b"periodic", b"none", b"periodic"]
