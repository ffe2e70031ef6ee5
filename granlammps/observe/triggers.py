"""When an observer records: ``Every(k)``, ``At(times)``, ``AtEnd()`` (after HOOMD-blue's triggers).

A trigger turns a run of ``n_steps`` steps of ``dt`` seconds into the sorted
step numbers at which its observer records (step 0 is the initial state,
step ``n_steps`` the final one).  Triggers are small frozen values: equal
triggers give equal schedules, so observers sharing one share a time axis.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granlammps.errors import ScenarioError, require


class Trigger:
    """Base class: :meth:`steps` gives the recording steps of a run."""

    def steps(self, n_steps: int, dt: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def check(self, n_steps: int, dt: float, field: str) -> None:
        """Refuse a trigger that cannot fire in this run (``field`` names it in the message)."""

    def count(self, n_steps: int) -> int:
        """How many recordings a run of ``n_steps`` steps makes (an upper bound, without building them)."""
        return 1


@dataclass(frozen=True)
class Every(Trigger):
    """Every ``k`` steps from step 0: 0, k, 2k, ... <= n_steps."""

    k: int = 1

    def __post_init__(self):
        ok = isinstance(self.k, (int, np.integer)) and not isinstance(self.k, bool) and self.k >= 1
        require(ok, "observe.every", "an integer >= 1 (steps)", self.k)
        object.__setattr__(self, "k", int(self.k))

    def steps(self, n_steps: int, dt: float) -> np.ndarray:
        return np.arange(0, n_steps + 1, self.k, dtype=np.int64)

    def count(self, n_steps: int) -> int:
        return n_steps // self.k + 1


@dataclass(frozen=True)
class At(Trigger):
    """At the steps nearest to ``times`` [s] (each within [0, duration])."""

    times: tuple[float, ...] = ()

    def __post_init__(self):
        try:
            arr = np.atleast_1d(np.asarray(self.times))
        except (TypeError, ValueError):  # ragged nested lists
            arr = None
        ok = arr is not None and arr.ndim == 1 and (arr.size == 0 or arr.dtype.kind in "iuf")
        require(ok, "observe.at_s", "a list of times [s] (numbers)", self.times)
        times = tuple(float(t) for t in arr)
        require(len(times) >= 1, "observe.at_s", "a list of at least one time [s]", self.times)
        require(all(np.isfinite(t) and t >= 0 for t in times), "observe.at_s", "times >= 0 s", times)
        object.__setattr__(self, "times", times)

    def steps(self, n_steps: int, dt: float) -> np.ndarray:
        return np.unique(np.rint(np.asarray(self.times) / dt).astype(np.int64))

    def count(self, n_steps: int) -> int:
        return len(self.times)

    def check(self, n_steps: int, dt: float, field: str) -> None:
        late = [t for t in self.times if t > (n_steps + 0.5) * dt]
        if late:
            raise ScenarioError(f"{field}: times must be <= the run's duration {n_steps * dt:.6g} s (got {late})")


@dataclass(frozen=True)
class AtEnd(Trigger):
    """Once, at the final step."""

    def steps(self, n_steps: int, dt: float) -> np.ndarray:
        return np.array([n_steps], dtype=np.int64)


def from_table(table: dict, field: str) -> Trigger:
    """The trigger of an ``[[observe]]`` table: ``every = k``, ``at_s = [...]`` or ``at_end = true``."""
    given = [k for k in ("every", "at_s", "at_end") if k in table]
    if len(given) > 1:
        raise ScenarioError(f"{field}: give one of every, at_s, at_end (got {given})")
    if "at_s" in table:
        return At(table["at_s"])
    if "at_end" in table:
        require(isinstance(table["at_end"], bool), f"{field}.at_end", "true or false", table["at_end"])
    if table.get("at_end"):
        return AtEnd()
    return Every(table.get("every", 1))
