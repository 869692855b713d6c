"""The one atomic-write helper of the project: every output file (run logs, metrics.json, tables,
reports, figures, animations) is written to a temporary file beside its path, flushed and renamed
onto it, so a reader sees the whole file or none (a killed process leaves only the temporary,
``.<name>.tmp-<pid>``, which the next run in the folder removes)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def plain_data(obj: Any) -> Any:
    """Nested numpy/tuple data -> plain Python (dict, list, float, int, bool, str, None)."""
    if isinstance(obj, Mapping):
        return {str(k): plain_data(v) for k, v in obj.items()}
    if isinstance(obj, Sequence) and not isinstance(obj, str | bytes):  # list, tuple, ListConfig
        return [plain_data(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain_data(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


def atomic_write(
    path: str | os.PathLike[str], write: Callable[[Path], None], fsync: bool = True, *, tmp_suffix: str = ""
) -> Path:
    """Run ``write(tmp)`` on a temporary file next to ``path``, then rename it onto ``path``.

    The temporary file is ``.<name>.tmp-<pid><tmp_suffix>`` (a writer that picks its format by
    the file's extension, e.g. ffmpeg, is given ``tmp_suffix``). With ``fsync`` the file and then
    the rename are flushed to disk. On any exception (including KeyboardInterrupt) the temporary
    file is removed, ``path`` is not touched and the exception propagates.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}{tmp_suffix}")
    try:
        write(tmp)
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if fsync:  # make the rename itself durable (best effort: not every platform allows it)
        try:
            fd = os.open(path.parent, os.O_RDONLY)
        except OSError:
            return path
        try:
            os.fsync(fd)
        except OSError:
            pass
        finally:
            os.close(fd)
    return path


def jsonable(obj: Any) -> Any:
    """Plain data for JSON: non-finite floats become None (JSON has no NaN or infinity)."""
    obj = plain_data(obj)
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json_atomic(path: str | os.PathLike[str], obj: Any, *, fsync: bool = True) -> Path:
    """Write ``obj`` as indented JSON (UTF-8, trailing newline) to ``path`` atomically.

    numpy scalars and arrays become numbers and lists; JSON has no NaN or infinity, so non-finite
    floats are written as ``null``. Returns the path. Nothing is left behind on failure.
    """
    text = json.dumps(jsonable(obj), indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    return write_text_atomic(path, text, fsync=fsync)


def write_text_atomic(path: str | os.PathLike[str], text: str, *, fsync: bool = True) -> Path:
    """Write UTF-8 text to ``path`` atomically (tables, reports). Returns the path."""
    return atomic_write(path, lambda tmp: tmp.write_bytes(text.encode("utf-8")), fsync)
