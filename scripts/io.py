"""Writers for run folders: JSON, text and figures, each written atomically.

The atomic mechanism itself lives in :mod:`common.atomic`; this adds JSON with
numpy values.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from common.atomic import (
    save_figure_atomic,
    write_bytes_atomic,
    write_text_atomic,
)

__all__ = ["save_figure_atomic", "write_bytes_atomic", "write_json_atomic", "write_text_atomic"]


def _to_jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot serialise {type(obj).__name__} to JSON")


def write_json_atomic(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically (numpy scalars and arrays allowed)."""
    text = json.dumps(obj, indent=2, sort_keys=False, default=_to_jsonable) + "\n"
    return write_bytes_atomic(path, text.encode())
