"""Errors a user can cause.

Every message names the offending field and the allowed range, so that the
CLI can print it on one line without a traceback.
"""

import numpy as np


class ScenarioError(ValueError):
    """A scene, packing or parameter is invalid (bad value, impossible request)."""


class LammpsUnavailableError(ScenarioError):
    """The LAMMPS Python module (or its MPI library) cannot be loaded."""


def require(condition: bool, field: str, allowed: str, value=None) -> None:
    """Raise :class:`ScenarioError` naming ``field`` and ``allowed`` unless ``condition``."""
    if not condition:
        if isinstance(value, np.generic):
            value = value.item()
        got = "" if value is None else f" (got {value!r})"
        raise ScenarioError(f"{field}: must be {allowed}{got}")
