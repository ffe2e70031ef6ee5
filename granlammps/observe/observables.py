"""What a scene asks to be measured, and how often.

A scene carries one :class:`Observables`; engines compute exactly the fields
that are switched on and nothing else (no dump, no ``compute pair/local`` and
no stored history that no requested result uses).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

from granlammps.errors import ScenarioError, require


@dataclass(frozen=True)
class Observables:
    """Requested observables of a run.

    every:          steps between two samples of the histories (time series).
    peak_every:     steps between two samples of the running peaks
                    (peak force, peak KE); 1 = every step.
    velocity_beads: bead indices whose velocity history [m/s] is recorded.
    contact_forces: contact indices c (contact between bead c and c+1) whose
                    force history [N] is recorded.
    peak_refine:    refine each sampled local maximum of the peak force by a
                    parabola through three samples (granlammps.observe.peaks; LAMMPS
                    engine, for peak_every > 1 on large packings).
    peak_force:     peak over time of the total compressive force per bead
                    (2.3)/(3.3) [N], and the time of that peak [s].
    peak_ke:        peak over time of the kinetic energy per bead [J].
    energy:         ensemble kinetic and potential energy histories [J].
    histories:      displacement and velocity of every bead at every sample
                    (LAMMPS: a dump file read back with MDAnalysis).
    momentum:       total momentum [kg m/s] at every sample (vector (3,) in
                    LAMMPS, along the chain in the chain engine).
    layer_velocities: layers (packings) whose mean velocity vector [m/s]
                    is recorded.
    layer_contacts: upper layers l of the layer pairs (l, l+1) whose mean
                    contact force [N] is recorded, split by contact class
                    I (lower sphere at -x or straight below) and II (at +x),
                    as the sum over the pair's contacts of each class divided
                    by the number of spheres in layer l.
    virial:         virial G(t) = sum_i m_i v_i u_i [J s] at every sample
                    (u from the reference state; chain engine only).
    """

    every: int = 10
    peak_every: int = 1
    velocity_beads: tuple[int, ...] = ()
    contact_forces: tuple[int, ...] = ()
    peak_force: bool = False
    peak_ke: bool = False
    energy: bool = False
    histories: bool = False
    virial: bool = False
    layer_velocities: tuple[int, ...] = ()
    layer_contacts: tuple[int, ...] = ()
    momentum: bool = False
    peak_refine: bool = False

    def __post_init__(self):
        require(int(self.every) == self.every and self.every >= 1, "observables.every", "an integer >= 1 (steps)", self.every)
        require(
            int(self.peak_every) == self.peak_every and self.peak_every >= 1,
            "observables.peak_every", "an integer >= 1 (steps)", self.peak_every,
        )
        object.__setattr__(self, "velocity_beads", tuple(int(i) for i in self.velocity_beads))
        object.__setattr__(self, "contact_forces", tuple(int(i) for i in self.contact_forces))
        object.__setattr__(self, "layer_velocities", tuple(int(i) for i in self.layer_velocities))
        object.__setattr__(self, "layer_contacts", tuple(int(i) for i in self.layer_contacts))

    @classmethod
    def from_dict(cls, data: dict) -> "Observables":
        """Build from a scene file's ``[observables]`` table; unknown keys are refused."""
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ScenarioError(f"observables: unknown key(s) {sorted(unknown)}; allowed: {sorted(known)}")
        return cls(**data)

    def check_indices(self, n_beads: int) -> None:
        """Refuse bead or contact indices outside the chain."""
        for i in self.velocity_beads:
            require(0 <= i < n_beads, "observables.velocity_beads", f"indices in [0, {n_beads - 1}]", i)
        for c in self.contact_forces:
            require(0 <= c < n_beads - 1, "observables.contact_forces", f"contact indices in [0, {n_beads - 2}]", c)

    def check_layers(self, n_layers: int) -> None:
        """Refuse layer indices outside a packing of ``n_layers`` layers."""
        for i in self.layer_velocities:
            require(0 <= i < n_layers, "observables.layer_velocities", f"layers in [0, {n_layers - 1}]", i)
        for i in self.layer_contacts:
            require(0 <= i < n_layers - 1, "observables.layer_contacts", f"upper layers in [0, {n_layers - 2}]", i)

    @property
    def needs_contacts(self) -> bool:
        """True if any requested quantity needs per-contact forces."""
        return bool(self.contact_forces or self.layer_contacts) or self.peak_force or self.energy

    @property
    def any(self) -> bool:
        """True if anything at all is requested."""
        return bool(self.velocity_beads or self.layer_velocities or self.needs_contacts or self.peak_ke
                    or self.histories or self.virial or self.momentum)
