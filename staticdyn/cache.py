"""The on-disk cache of a model's built CasADi functions (and their compiled C, beside them).

Building a model's functions (muscle paths and their Jacobian, inverse dynamics, muscle
force factors) takes longer than evaluating them; a second process on the same model loads
them instead, with CasADi's own serialization (``Function.serialize`` /
``Function.deserialize``).

Where: ``$STATICDYN_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/staticdyn``, else
``~/.cache/staticdyn`` (``%LOCALAPPDATA%\\staticdyn\\cache`` on Windows). ``STATICDYN_CACHE=0``
(or ``off``, ``no``, ``false``) turns it off: functions are built in every process and nothing
is written. :func:`clear_cache` (``staticdyn cache --clear``) empties it.

An entry is keyed by a SHA-256 of the model's content (:meth:`Model.to_dict`, every number of
the model file), the function's name and options, the staticdyn version and its source code,
and the CasADi version: a changed model, option, staticdyn or CasADi is a different key, never
a stale hit. Each file carries a checksum of its payload; a file that does not match it, or
that CasADi cannot read, is removed and the function rebuilt. Files are written to a temporary
name and renamed, so a reader never sees half a file, also with several processes at once.

Layout: ``<cache>/functions/<code version>/<key>.casadi`` and
``<cache>/compiled/<code version>/<key>.so`` (+ ``.sha256``); the folders of other code
versions are pruned after :data:`PRUNE_AFTER_DAYS` days without a write.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import sys
from pathlib import Path
from typing import Any

#: Environment variable naming the cache directory.
CACHE_DIR_VARIABLE = "STATICDYN_CACHE_DIR"
#: Environment variable turning the cache off (``0``, ``off``, ``no``, ``false``).
CACHE_VARIABLE = "STATICDYN_CACHE"
#: Set by a process for the compiler process it starts (:mod:`staticdyn.model.compiled`), so
#: that the child files its library under the parent's code version, even if the source
#: changed in between.
CODE_VERSION_VARIABLE = "STATICDYN_CODE_VERSION"
_OFF = ("0", "off", "no", "false")
_MAGIC = b"staticdyn-cache 1\n"
#: The cache's folders: serialized functions, compiled libraries. Each holds one folder per
#: code version (:func:`code_version`); another version's folder untouched for
#: :data:`PRUNE_AFTER_DAYS` days is removed when this version first writes.
KINDS = ("functions", "compiled")
PRUNE_AFTER_DAYS = 14


def cache_enabled() -> bool:
    """Whether the disk cache is on (``STATICDYN_CACHE`` is not ``0``/``off``/...)."""
    return os.environ.get(CACHE_VARIABLE, "").strip().lower() not in _OFF


def cache_directory() -> Path:
    """The cache directory (not created here): ``$STATICDYN_CACHE_DIR``, else the user's
    cache directory + ``staticdyn``."""
    explicit = os.environ.get(CACHE_DIR_VARIABLE, "").strip()
    if explicit:
        return Path(explicit).expanduser()
    if sys.platform == "win32" and os.environ.get("LOCALAPPDATA"):
        return Path(os.environ["LOCALAPPDATA"]) / "staticdyn" / "cache"
    base = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(base) if base else Path.home() / ".cache") / "staticdyn"


def clear_cache() -> int:
    """Remove every cached function and compiled library; the number of files removed."""
    directory = cache_directory()
    removed = 0
    for kind in KINDS:
        folder = directory / kind
        if folder.is_dir():
            removed += sum(1 for path in folder.rglob("*") if path.is_file())
            shutil.rmtree(folder, ignore_errors=True)
    return removed


def cache_summary() -> dict[str, Any]:
    """Where the cache is, whether it is on, and how many files and bytes it holds."""
    directory = cache_directory()
    summary: dict[str, Any] = {"directory": str(directory), "enabled": cache_enabled()}
    for kind in KINDS:
        folder = directory / kind
        files = [p for p in folder.rglob("*") if p.is_file()] if folder.is_dir() else []
        summary[kind] = {"files": len(files), "bytes": sum(p.stat().st_size for p in files)}
    return summary


@functools.cache
def code_version() -> str:
    """A digest of what a cached function depends on besides the model: the staticdyn
    version and source files (so editing the code invalidates the cache) and CasADi's
    version (its serialization format)."""
    inherited = os.environ.get(CODE_VERSION_VARIABLE, "").strip()
    if inherited:
        return inherited
    import casadi

    from staticdyn import __version__

    digest = hashlib.sha256(f"staticdyn {__version__} casadi {casadi.__version__}".encode())
    package = Path(__file__).resolve().parent
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def model_digest(model: Any) -> str:
    """SHA-256 of a model's content (its :meth:`to_dict` document, keys sorted)."""
    text = json.dumps(model.to_dict(), sort_keys=True, separators=(",", ":"), default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def entry_key(model_hash: str, name: str) -> str:
    """The key of function ``name`` (name and options, e.g. ``paths:None``) of the model whose
    :func:`model_digest` is ``model_hash``, for this code version."""
    return hashlib.sha256(f"{code_version()}\n{model_hash}\n{name}".encode()).hexdigest()


def entry_path(kind: str, key: str, suffix: str) -> Path:
    """The file of entry ``key`` in folder ``kind`` (``functions`` or ``compiled``), in this
    code version's folder."""
    return cache_directory() / kind / code_version()[:16] / f"{key}{suffix}"


def prepare_folder(path: Path) -> None:
    """Create the folder of entry file ``path``; when it is new, remove the folders of other
    code versions that nothing has written to for :data:`PRUNE_AFTER_DAYS` days."""
    import time

    folder = path.parent
    if folder.is_dir():
        return
    folder.mkdir(parents=True, exist_ok=True)
    limit = time.time() - PRUNE_AFTER_DAYS * 86400.0
    for sibling in folder.parent.iterdir():
        try:
            if sibling != folder and sibling.is_dir() and sibling.stat().st_mtime < limit:
                shutil.rmtree(sibling, ignore_errors=True)
        except OSError:
            pass


def write_entry(path: Path, payload: bytes) -> None:
    """Write ``payload`` with its checksum to ``path``, atomically (temporary file + rename).
    A cache that cannot be written (read-only, full disk) is skipped silently."""
    from staticdyn.atomic import atomic_path

    header = _MAGIC + hashlib.sha256(payload).hexdigest().encode() + b"\n"
    try:
        prepare_folder(path)
        with atomic_path(path) as temporary:
            temporary.write_bytes(header + payload)
    except OSError:
        pass


def write_text_atomic(path: Path, text: str) -> None:
    """Write a small text file of the cache atomically (skipped if the cache is read-only)."""
    from staticdyn.atomic import atomic_write_text

    try:
        prepare_folder(path)
        atomic_write_text(path, text)
    except OSError:
        pass


def read_entry(path: Path) -> bytes | None:
    """The payload of ``path`` if the file exists and its checksum matches; a damaged file is
    removed and None returned, as for a missing one."""
    try:
        content = path.read_bytes()
    except OSError:
        return None
    head = len(_MAGIC)
    checksum, payload = content[head:head + 64], content[head + 65:]
    if (content[:head] != _MAGIC or content[head + 64:head + 65] != b"\n"
            or hashlib.sha256(payload).hexdigest().encode() != checksum):
        discard(path)
        return None
    return payload


def discard(path: Path) -> None:
    """Remove a damaged entry (ignoring a file already gone or a read-only cache)."""
    try:
        path.unlink()
    except OSError:
        pass


def load_function(key: str):
    """The ``casadi.Function`` stored under ``key``, or None (missing, damaged, unreadable)."""
    if not cache_enabled():
        return None
    import casadi

    path = entry_path("functions", key, ".casadi")
    payload = read_entry(path)
    if payload is None:
        return None
    try:
        return casadi.Function.deserialize(payload.decode())
    except (RuntimeError, UnicodeDecodeError):
        discard(path)
        return None


def save_function(key: str, function) -> None:
    """Store ``function`` under ``key`` (no-op when the cache is off)."""
    if cache_enabled():
        write_entry(entry_path("functions", key, ".casadi"), function.serialize().encode())
