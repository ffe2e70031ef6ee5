"""Observers (what a run records) and their triggers (when)."""
from granlammps.observe.observers import (ContactForce, Energy, ForceSnapshot, LayerContactForce, LayerVelocity,
                                          Momentum, Observer, ParticleVelocity, PeakContactForce, PeakForce, PeakKE, Snapshot,
                                          Span,
                                          Virial)
from granlammps.observe.triggers import At, AtEnd, Every, Trigger

__all__ = ["Observer", "ParticleVelocity", "ContactForce", "Energy", "Momentum", "Virial", "Snapshot", "ForceSnapshot", "PeakForce",
           "PeakKE", "PeakContactForce", "LayerVelocity", "LayerContactForce", "Span", "Trigger", "Every", "At", "AtEnd"]
