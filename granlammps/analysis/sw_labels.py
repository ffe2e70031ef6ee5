"""Names of the dimer chain's solitary waves (SW1, SW2, ...; SPEC.md §5), matched to the asymptotic roots.

The thesis numbers its eight solitary waves at alpha = 0.6436 from the smallest eps (SW1 ~ 0.008) to
the largest (SW8 ~ 0.8); the asymptotic fast dynamics (5.30) has a root near each of SW1..SW6 and
more below SW1 (they accumulate towards eps -> 0), the largest root being SW6.  A grid scan may miss
the shallow minima at small eps, so counting the found minima from the smallest would shift every
name; instead each found eps is named after the asymptotic root nearest to it (in log eps; the
largest root is SW6, the one below it SW5, ...), and the found eps above the largest root continue
SW7, SW8, ... in order.  A found eps with no root within a factor ``match`` (or sharing its nearest
root with a closer one) is named ``"unmatched-<eps>"``.  Pure functions on non-dimensional eps.
"""
from __future__ import annotations

import numpy as np

from granlammps.errors import require

#: the name of the largest asymptotic root (the thesis' single-peak solitary wave, SW6)
LARGEST_ROOT_NAME = 6


def label_solitary_waves(found, roots, match: float = 1.3) -> dict:
    """{name: eps} of the found solitary-wave eps (ascending input not required), named after ``roots``
    (the asymptotic roots, any order) as the module docstring says; ``match`` > 1 the largest ratio
    between a found eps and its root."""
    found = np.sort(np.asarray(found, float))
    roots = np.sort(np.asarray(roots, float))
    require(match > 1, "match", "> 1", match)
    require(found.size == 0 or np.all(found > 0), "found eps", "> 0", found.tolist())
    require(roots.size > 0 and np.all(roots > 0), "roots", "at least one asymptotic root, all > 0", roots.tolist())
    top = roots[-1]
    names, taken = {}, {}
    above = found[found > top * match]
    for e in found[found <= top * match]:
        j = int(np.argmin(np.abs(np.log(roots / e))))
        if abs(np.log(roots[j] / e)) > np.log(match):
            names[f"unmatched-{e:.6g}"] = float(e)
            continue
        if j in taken:  # two found minima near one root: the closer keeps the name
            other = taken[j]
            if abs(np.log(roots[j] / e)) >= abs(np.log(roots[j] / other)):
                names[f"unmatched-{e:.6g}"] = float(e)
                continue
            names[f"unmatched-{other:.6g}"] = names.pop(_name(j, roots.size))
        taken[j] = e
        names[_name(j, roots.size)] = float(e)
    for k, e in enumerate(above):
        names[f"SW{LARGEST_ROOT_NAME + 1 + k}"] = float(e)
    return dict(sorted(names.items(), key=lambda kv: kv[1]))


def _name(j: int, n_roots: int) -> str:
    """Name of root ``j`` of ``n_roots`` ascending roots: the last is SW6, ..., SW1; the roots below SW1
    are ``below-SW1-1``, ``below-SW1-2``, ... downwards."""
    k = LARGEST_ROOT_NAME - (n_roots - 1 - j)
    return f"SW{k}" if k >= 1 else f"below-SW1-{1 - k}"
