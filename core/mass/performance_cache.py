"""A disk cache of each aircraft type's performance record, so that a run need not import openap.

Importing openap costs about 0.7 s (its ``__init__`` loads scipy.signal), and tabulating a
type's thrust (``performance.build_thrust_tables``) another 0.3 s: most of a short
``viz-app estimate``. The record (thrust tables, mass limits, wing, clean polar) is written
once per type, and the flap and gear polars as they are asked for; later runs read them back,
bit for bit what openap gave (``tests/core/mass/test_performance_cache.py``).

- Where: ``$VIZ_APP_CACHE_DIR``, else ``$XDG_CACHE_HOME/viz-app``, else ``~/.cache/viz-app``.
- Key: openap's installed version, the thrust grid and ``FORMAT``; a change of any gives new
  files, so a record never outlives the data or the code it came from.
- A file that cannot be read is built again; a folder that cannot be written leaves the cache
  off (the run computes, as without it). Files are written whole, then renamed into place.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

FORMAT = 1  # bump when what is stored, or how it is computed, changes
_META = "meta_json"


def openap_folder() -> Path:
    """openap's package folder, found without importing it."""
    spec = importlib.util.find_spec("openap")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError("openap is not installed")
    return Path(next(iter(spec.submodule_search_locations)))


def folder() -> Path:
    """The cache folder (module docstring)."""
    given = os.environ.get("VIZ_APP_CACHE_DIR")
    if given:
        return Path(given)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "viz-app"


def key(grid: Sequence[np.ndarray]) -> str:
    """The records' key: openap's version, the thrust grid's nodes and ``FORMAT``."""
    h = hashlib.sha256(f"openap {importlib.metadata.version('openap')} format {FORMAT}".encode())
    for axis in grid:
        h.update(np.ascontiguousarray(axis, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def _path(code: str, k: str, kind: str) -> Path:
    return folder() / f"{kind}-{code}-{k}.{'npz' if kind == 'performance' else 'json'}"


def _write(path: Path, write: Any) -> None:
    """Write through a temporary file in the same folder, then rename; no error if it fails."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                write(f)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    except OSError:
        pass


def load_record(code: str, k: str) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
    """(arrays, fields) of a type's stored record, or None if there is none that reads."""
    try:
        with np.load(_path(code, k, "performance"), allow_pickle=False) as z:
            arrays = {name: z[name] for name in z.files if name != _META}
            fields = json.loads(str(z[_META]))
        return arrays, fields
    except (OSError, ValueError, KeyError, EOFError):
        return None


def save_record(code: str, k: str, arrays: dict[str, np.ndarray], fields: dict[str, Any]) -> None:
    """Store a type's record (arrays and JSON-able fields)."""
    stored: dict[str, Any] = {**arrays, _META: np.array(json.dumps(fields))}
    _write(_path(code, k, "performance"), lambda f: np.savez(f, **stored))


def _polar_name(flap_deg: float, gear_down: bool) -> str:
    return f"{float(flap_deg)!r} {'down' if gear_down else 'up'}"


def load_polars(code: str, k: str) -> dict[str, list[float]]:
    """The flap and gear polars stored for a type, by ``_polar_name``."""
    try:
        stored = json.loads(_path(code, k, "polars").read_text())
        return {str(n): [float(v) for v in cd0_k] for n, cd0_k in stored.items()}
    except (OSError, ValueError, TypeError, AttributeError):
        return {}


def load_polar(code: str, k: str, flap_deg: float, gear_down: bool) -> tuple[float, float] | None:
    """(C_d0, k) stored for a configuration, or None."""
    found = load_polars(code, k).get(_polar_name(flap_deg, gear_down))
    return None if found is None or len(found) != 2 else (found[0], found[1])


def save_polar(code: str, k: str, flap_deg: float, gear_down: bool, cd0: float,
               k_induced: float) -> None:
    """Add a configuration's polar to the type's stored polars."""
    polars = load_polars(code, k)
    polars[_polar_name(flap_deg, gear_down)] = [cd0, k_induced]
    _write(_path(code, k, "polars"), lambda f: f.write(json.dumps(polars).encode()))
