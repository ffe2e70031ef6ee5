"""The one window type of the analyses: an inclusive index range where a wave is formed.

``Window(first, last)`` selects beads, layers or layer pairs ``first..last``.
Two rules name where a wave has formed and is not yet disturbed by the far end:

* :meth:`Window.solitary` (ordered chains, SPEC.md §2): skip 20 beads at the
  struck end (formation, at most a quarter of the chain) and the last 20 %.
* :meth:`Window.wavefront` (planar fronts, SPEC.md §4): layer pairs
  max(5, n/4) .. n-1-max(3, n/10) of n observed pairs (at least 8).
"""
from __future__ import annotations

from dataclasses import dataclass

from granlammps.errors import require


@dataclass(frozen=True)
class Window:
    """Indices ``first``..``last`` (inclusive)."""

    first: int
    last: int

    @classmethod
    def solitary(cls, n_beads: int) -> "Window":
        """Skip 20 beads at the struck end (at most n/4) and 20 % at the far end."""
        first = min(20, n_beads // 4)
        return cls(first, max(first + 2, int(0.8 * n_beads)))

    @classmethod
    def wavefront(cls, n: int) -> "Window":
        """Layer pairs max(5, n//4) .. n-1-max(3, n//10) of ``n`` observed pairs."""
        require(n >= 8, "layers", ">= 8 observed layer pairs for a wavefront fit", n)
        return cls(max(5, n // 4), n - 1 - max(3, n // 10))

    @property
    def slice(self) -> slice:
        return slice(self.first, self.last + 1)
