"""Compiled C versions of a model's cached CasADi functions, made once per model.

CasADi's SX virtual machine runs a model's muscle paths at about 6 ns an instruction; the
same function as C (``casadi.CodeGenerator``), compiled with the machine's C compiler at
``-O1``, runs 4-8 times faster with the same numbers, operation for operation (IEEE double,
no fast-math, no fused multiply-add: ``-ffp-contract=off``; the same libm). A function with a
disk-cache entry (:mod:`staticdyn.cache`) of at least :data:`MIN_INSTRUCTIONS` instructions
is compiled to ``<cache>/compiled/<key>.so`` beside it; a compiled library is used only after
it has reproduced the function on test inputs.

``STATICDYN_COMPILE`` says when:

- ``background`` (the default): the first process that needs a function starts its
  compilation in a separate, low-priority process and goes on with the virtual machine; later
  evaluations (in this process once the library is there, and in later processes) use it.
- ``wait``: compile in this process before evaluating (benchmarks, tests).
- ``0`` / ``off``: never compile.

Without a C compiler (``$CC``, ``cc`` or ``gcc`` on the path), on Windows, or with the cache
off, nothing is compiled and everything runs as before. A failed compilation is recorded
(``<key>.failed``, with the compiler's message) and not retried until the cache is cleared.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import casadi
import numpy as np

from staticdyn import cache

#: Environment variable: ``background`` (default), ``wait`` or ``0``/``off``.
COMPILE_VARIABLE = "STATICDYN_COMPILE"
#: Smaller functions gain too little to be worth a compiler run.
MIN_INSTRUCTIONS = 1000
#: The compiler's flags: IEEE arithmetic exactly as the virtual machine does it.
FLAGS = ("-fPIC", "-shared", "-O1", "-g0", "-ffp-contract=off", "-fno-fast-math")
#: A compilation (lock file) older than this (s) is taken to have died.
STALE_LOCK_S = 1800.0
#: Longest a compiler run may take (s).
COMPILE_TIMEOUT_S = 1200.0

_lock = threading.Lock()
_loaded: dict[str, casadi.Function | None] = {}
_last_look: dict[str, float] = {}


def compile_mode() -> str:
    """``background``, ``wait`` or ``off`` (from ``STATICDYN_COMPILE``)."""
    value = os.environ.get(COMPILE_VARIABLE, "").strip().lower()
    if value in ("0", "off", "no", "false", "never"):
        return "off"
    return "wait" if value in ("wait", "foreground", "always", "1") else "background"


def compiler() -> str | None:
    """The C compiler: ``$CC``, else ``cc`` or ``gcc`` on the path; None if there is none (or
    on Windows)."""
    if sys.platform == "win32":
        return None
    explicit = os.environ.get("CC", "").strip()
    if explicit:
        return shutil.which(explicit)
    return shutil.which("cc") or shutil.which("gcc")


def compiled_paths(key: str) -> tuple[Path, Path, Path, Path]:
    """Library, its checksum, the failure record and the lock of entry ``key``."""
    platform_key = hashlib.sha256(
        f"{key}\n{sys.platform}\n{os.uname().machine if hasattr(os, 'uname') else ''}\n"
        f"{' '.join(FLAGS)}".encode()).hexdigest()
    library = cache.entry_path("compiled", platform_key, ".so")
    return (library, library.with_suffix(".sha256"), library.with_suffix(".failed"),
            library.with_suffix(".lock"))


def load_compiled(key: str) -> casadi.Function | None:
    """The compiled function of entry ``key`` if its library is there and matches its
    checksum (a damaged library is removed)."""
    library, checksum, _, _ = compiled_paths(key)
    try:
        expected = checksum.read_text().strip()
        content = library.read_bytes()
    except OSError:
        return None
    if hashlib.sha256(content).hexdigest() != expected:
        cache.discard(checksum)
        cache.discard(library)
        return None
    try:
        return casadi.external(_symbol(key), str(library))
    except RuntimeError:
        cache.discard(checksum)
        cache.discard(library)
        return None


def _symbol(key: str) -> str:
    """The C name of a compiled function (unique per entry)."""
    return f"staticdyn_{key[:24]}"


def compiled_function(function: casadi.Function, key: str) -> casadi.Function | None:
    """The compiled version of ``function`` (disk-cache entry ``key``), or None while there
    is none (then evaluate ``function`` itself). Starts or runs the compilation as
    ``STATICDYN_COMPILE`` says; see the module docstring."""
    mode = compile_mode()
    if mode == "off" or not cache.cache_enabled():
        return None
    where = f"{cache.cache_directory()}\n{key}"  # per cache directory and entry
    now = time.monotonic()
    with _lock:
        if where in _loaded:
            return _loaded[where]
        if now - _last_look.get(where, -1e9) < 1.0:
            return None  # a compilation under way: look again in a second
        _last_look[where] = now
    _, _, failed, lock = compiled_paths(key)
    if function.n_instructions() < MIN_INSTRUCTIONS:
        return _remember(where, None)
    loaded = load_compiled(key)
    if loaded is not None:
        return _remember(where, loaded)
    if failed.exists() or compiler() is None:
        return _remember(where, None)
    if mode == "wait":
        compile_entry(function, key)
        return _remember(where, load_compiled(key))
    if _take_lock(lock):
        _start_background(key)
    return None


def _remember(key: str, value: casadi.Function | None) -> casadi.Function | None:
    with _lock:
        _loaded[key] = value
    return value


def _take_lock(lock: Path) -> bool:
    """Create ``lock`` (True) unless a live compilation holds it."""
    try:
        cache.prepare_folder(lock)
        if time.time() - lock.stat().st_mtime > STALE_LOCK_S:
            cache.discard(lock)
    except OSError:
        pass
    try:
        handle = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except OSError:
        return False
    os.write(handle, str(os.getpid()).encode())
    os.close(handle)
    return True


def _start_background(key: str) -> None:
    """Compile entry ``key`` in a detached, low-priority process (it reads the function from
    the disk cache, compiles, checks and installs the library, and removes the lock)."""
    # the child imports this staticdyn, wherever it was imported from here
    source = str(Path(__file__).resolve().parents[2])
    path = os.pathsep.join(p for p in (source, os.environ.get("PYTHONPATH", "")) if p)
    try:
        subprocess.Popen([sys.executable, "-m", "staticdyn.model.compiled", key],
                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, start_new_session=True,
                         env={**os.environ, COMPILE_VARIABLE: "off", "PYTHONPATH": path,
                              cache.CODE_VERSION_VARIABLE: cache.code_version()})
    except OSError:
        cache.discard(compiled_paths(key)[3])


def compile_entry(function: casadi.Function, key: str) -> bool:
    """Generate C for ``function``, compile it and install the library of entry ``key`` if
    it reproduces ``function`` on test inputs; a failure is recorded. True on success."""
    from staticdyn.model.evaluation import dense_function

    library, checksum, failed, lock = compiled_paths(key)
    tool = compiler()
    if tool is None:
        return False
    dense = dense_function(function)
    symbols = dense.mx_in()
    named = casadi.Function(_symbol(key), symbols, dense.call(symbols))
    try:
        cache.prepare_folder(library)
        with tempfile.TemporaryDirectory(prefix=".compile-", dir=library.parent) as folder:
            source = Path(folder) / f"{_symbol(key)}.c"
            generator = casadi.CodeGenerator(source.name, {"with_header": False})
            generator.add(named)
            generator.generate(f"{folder}{os.sep}")
            output = Path(folder) / "library.so"
            done = subprocess.run([tool, *FLAGS, str(source), "-o", str(output), "-lm"],
                                  capture_output=True, text=True, timeout=COMPILE_TIMEOUT_S)
            if done.returncode != 0:
                raise RuntimeError(f"{tool} failed:\n{done.stderr[-4000:]}")
            problem = _check(named, casadi.external(_symbol(key), str(output)))
            if problem:
                raise RuntimeError(problem)
            digest = hashlib.sha256(output.read_bytes()).hexdigest()
            os.replace(output, library)
            cache.write_text_atomic(checksum, digest + "\n")
        return True
    except (OSError, RuntimeError, subprocess.SubprocessError) as error:
        cache.write_text_atomic(failed, f"{error}\n")
        return False
    finally:
        cache.discard(lock)


def _check(function: casadi.Function, compiled: casadi.Function) -> str | None:
    """None when ``compiled`` gives exactly ``function``'s outputs on a few test inputs; else
    why not."""
    generator = np.random.default_rng(0)
    for trial in range(3):
        inputs = [generator.uniform(-1.0, 1.0, function.size_in(i)) for i in
                  range(function.n_in())]
        expected = function.call(inputs)
        got = compiled.call(inputs)
        for i, (a, b) in enumerate(zip(expected, got, strict=True)):
            a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
            if not np.array_equal(a, b, equal_nan=True):  # the same operations: exactly
                return (f"compiled {function.name()} differs from CasADi's evaluation "
                        f"(output {i}, test {trial}): max |difference| "
                        f"{np.nanmax(np.abs(a - b)):.3g}")
    return None


def main(argv: list[str]) -> int:
    """``python -m staticdyn.model.compiled KEY``: compile a cached function (background)."""
    key = argv[1]
    try:
        os.nice(10)
    except (AttributeError, OSError):
        pass
    function = cache.load_function(key)
    if function is None:
        cache.discard(compiled_paths(key)[3])
        return 1
    return 0 if compile_entry(function, key) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
