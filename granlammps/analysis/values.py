"""Helpers for the ``values`` of a reproduction's result.json."""
from __future__ import annotations

import numpy as np


def json_safe(obj):
    """``obj`` with every non-finite float replaced by None (JSON null), recursively through dicts,
    lists and tuples (tuples become lists)."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return obj
