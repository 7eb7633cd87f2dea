"""`--out` and input-file checks of :mod:`scripts.argcheck`: ``--out`` can be created and written,
and every input file or folder exists and reads as what it should be (a scenario, a model
checkpoint, a YAML config, Nav2 primitives, a costmap, shard folders).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from scripts.errors import UserError

#: commands whose ``--out`` is one file, not a folder
OUT_IS_FILE = {"bench"}
#: command -> entries of ``--out`` that ``--overwrite`` leaves in place (reused inputs)
OUT_KEEP = {"stream": ("data",)}


def _fail(flag: str, value: Any, why: str) -> UserError:
    shown = repr(value) if isinstance(value, str) else str(value)
    return UserError(f"{flag} {shown}: {why}")


# ----------------------------------------------------------------------------- files


def _existing_ancestor(p: Path) -> Path:
    p = p.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _probe_writable(flag: str, value: str, folder: Path) -> None:
    """Create and delete a temporary file in ``folder`` (catches read-only file systems too)."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".go2trav-probe-", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise _fail(flag, value, f"cannot write in {folder} ({exc.strerror or exc})") from None


def check_out(command: str, value: str, overwrite: bool, append: bool) -> None:
    """``--out`` can be written: a folder (a file for :data:`OUT_IS_FILE`) that is not an existing
    file, whose nearest existing ancestor is a writable folder, and that is empty unless
    ``overwrite`` or ``append``."""
    p = Path(value)
    if command in OUT_IS_FILE:
        if p.is_dir():
            raise _fail("--out", value, "is a folder; give the JSON file to write")
        if p.is_file() and not overwrite:
            raise _fail(
                "--out",
                value,
                "already holds an earlier result; give a new file, or --overwrite to move it to "
                "OUT.prev-<date>-<time>.json",
            )
    elif p.exists() and not p.is_dir():
        raise _fail("--out", value, "is an existing file; give a folder")
    anc = _existing_ancestor(p if command not in OUT_IS_FILE else p.parent)
    if not anc.is_dir():
        raise _fail("--out", value, f"{anc} is a file, so the folder cannot be created")
    _probe_writable("--out", value, anc)
    if command not in OUT_IS_FILE and p.is_dir() and not (overwrite or append):
        n = sum(1 for _ in p.iterdir())
        shards = len(list(p.glob("shard_*.npz"))) if command == "collect" else 0
        what = f"{shards} shards of an earlier collect" if shards else f"{n} entries of an earlier run"
        also = ", --append to add to them" if shards else ""
        if n:
            raise _fail(
                "--out",
                value,
                f"already holds {what}; give a new folder{also}, or --overwrite to move "
                "the old run to OUT.prev-<date>-<time>",
            )


def _input_path(flag: str, value: Any, kind: str = "file") -> Path:
    p = Path(value)
    ok = p.is_file() if kind == "file" else p.is_dir()
    if not ok:
        raise _fail(
            flag, str(value), f"no such {kind}" + (" (it is a folder)" if kind == "file" and p.is_dir() else "")
        )
    if not os.access(p, os.R_OK):
        raise _fail(flag, str(value), "is not readable")
    return p


def check_model(flag: str, value: str) -> None:
    """A regressor checkpoint that loads and predicts finite values."""
    import numpy as np

    from traversability.learning.regressor import TraversabilityModel

    _input_path(flag, value)
    try:
        model = TraversabilityModel.load(value)
        pred = model.predict(np.zeros((2, model.config.input_dim), dtype=np.float32))
    except (ValueError, TypeError, KeyError, RuntimeError) as exc:
        raise _fail(flag, value, f"not a usable model checkpoint ({' '.join(str(exc).split())[:200]})") from None
    if not all(np.all(np.isfinite(np.asarray(getattr(pred, f)))) for f in ("mean",)):
        raise _fail(flag, value, "the model predicts non-finite values")
    from traversability.perception.features import TextureBackboneConfig

    want, cfg = TextureBackboneConfig().descriptor_dim, model.config  # the backbone map / trials / stream run
    if cfg.descriptor_dim != want:
        plus = " plus the view distance" if cfg.distance_input else ""
        raise _fail(flag, value, f"takes {cfg.descriptor_dim}-d descriptors{plus}; the texture backbone gives {want}")


def check_yaml(flag: str, value: str) -> None:
    """A UTF-8 YAML file holding a mapping (or nothing)."""
    import yaml

    p = _input_path(flag, value)
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise _fail(flag, value, f"is not UTF-8 text (byte offset {exc.start})") from None
    except yaml.YAMLError as exc:
        raise _fail(flag, value, f"is not valid YAML ({' '.join(str(exc).split())[:160]})") from None
    if data is not None and not isinstance(data, dict):
        raise _fail(flag, value, f"must hold a mapping of sections, got {type(data).__name__}")


def check_scenario(value: str):
    from scripts.errors import load_scenario_arg

    return load_scenario_arg(value)


def check_primitives(flag: str, value: str) -> None:
    from planning.primitives import load_nav2_primitives

    _input_path(flag, value)
    try:
        load_nav2_primitives(value)
    except (ValueError, KeyError, TypeError, OSError) as exc:
        raise _fail(flag, value, f"not a Nav2 lattice primitives file ({' '.join(str(exc).split())[:160]})") from None


def check_costmap(flag: str, value: str) -> None:
    import zipfile

    import numpy as np

    _input_path(flag, value)
    try:
        with np.load(value, allow_pickle=False) as z:
            missing = [k for k in ("tau", "origin_xy", "resolution_m") if k not in z.files]
            tau = z["tau"] if not missing else None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise _fail(flag, value, f"not a readable npz file ({exc})") from None
    if missing:
        raise _fail(flag, value, f"lacks {missing}")
    if tau.ndim != 2 or tau.size == 0:
        raise _fail(flag, value, f"tau must be a non-empty 2-D grid, got shape {tau.shape}")
