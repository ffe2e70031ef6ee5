"""Scenes: what is simulated (particles, materials, randomness, impact, time, observers), engine-free."""
from granlammps.scene.batch import Batch
from granlammps.scene.chain import ChainRandomness, ChainScene
from granlammps.scene.ensemble import Ensemble
from granlammps.scene.files import bundled_scene, load_scene
from granlammps.scene.packing import Impact, MassRandomness, PackingScene

__all__ = ["ChainScene", "ChainRandomness", "PackingScene", "Impact", "MassRandomness", "Ensemble", "Batch", "load_scene",
           "bundled_scene"]
