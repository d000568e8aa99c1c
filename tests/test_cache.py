"""The disk cache of a model's CasADi functions (``staticdyn.cache``) and their compiled C
(``staticdyn.model.compiled``): a hit, a miss after a model change, a damaged file rebuilt,
the environment variables, the cache off; compiled evaluation equal to CasADi's. Real CasADi
functions and real files, each test in its own ``tmp_path`` cache (never ~/.cache)."""

from __future__ import annotations

import dataclasses
import os
import time

import casadi
import numpy as np
import pytest

from staticdyn import cache
from staticdyn.cli import main
from staticdyn.model import compiled
from staticdyn.model.builtin import load_model
from staticdyn.model.evaluation import dense_function, evaluate_frames, registered_key
from staticdyn.model.multibody import cached, forward_kinematics_function

MODEL = "gait10dof18musc"


def fresh(name: str = MODEL):
    """A new Model object of a built-in model (``load_model`` shares one): to the in-memory
    cache of built functions, a model it has not seen, as in a new process."""
    return dataclasses.replace(load_model(name))


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    """A fresh cache directory (STATICDYN_CACHE_DIR), the cache on, no compiler runs."""
    folder = tmp_path / "cache"
    monkeypatch.setenv(cache.CACHE_DIR_VARIABLE, str(folder))
    monkeypatch.delenv(cache.CACHE_VARIABLE, raising=False)
    monkeypatch.setenv(compiled.COMPILE_VARIABLE, "off")
    return folder


def mass_function(model, builds: list):
    """A real CasADi function of the model's numbers (q ↦ total mass × q), built through the
    model's persistent cache; ``builds`` counts the builds."""
    def build():
        builds.append(model.name)
        q = casadi.SX.sym("q", model.n_coordinates)
        return casadi.Function("mass_times_q", [q], [model.total_mass * casadi.sin(q)])
    return cached(model, "test:mass_times_q", build, persist=True)


def entries(folder, kind="functions"):
    return sorted(p for p in (folder / kind).rglob("*") if p.is_file())


def test_second_model_object_loads_the_function_from_disk(cache_dir):
    """A hit: a new Model object of the same model (a new process, as far as the in-memory
    cache is concerned) loads the function instead of building it, same numbers."""
    builds: list = []
    first = mass_function(fresh(), builds)
    second = mass_function(fresh(), builds)
    assert builds == [MODEL]
    assert len(entries(cache_dir)) == 1
    q = np.linspace(-1, 1, 10)
    assert np.array_equal(first(q).full(), second(q).full())


def test_changed_model_misses_the_cache(cache_dir):
    """A model whose content differs (one body mass) has another key: built, not loaded."""
    builds: list = []
    model = fresh()
    heavier = dataclasses.replace(model, bodies=(dataclasses.replace(
        model.bodies[0], mass=model.bodies[0].mass + 1.0),) + model.bodies[1:])
    mass_function(model, builds)
    changed = mass_function(heavier, builds)
    assert len(builds) == 2 and len(entries(cache_dir)) == 2
    assert float(changed(np.full(model.n_coordinates, np.pi / 2))[0]) == pytest.approx(
        heavier.total_mass)


@pytest.mark.parametrize("damage", ["flipped byte", "truncated", "garbage", "empty"])
def test_damaged_entry_is_rebuilt(cache_dir, damage):
    """A file that does not match its checksum (or is not a cache file at all) is never
    loaded: the function is rebuilt and the file replaced by a good one."""
    builds: list = []
    mass_function(fresh(), builds)
    (path,) = entries(cache_dir)
    content = path.read_bytes()
    damaged = {"flipped byte": content[:-10] + bytes([content[-10] ^ 1]) + content[-9:],
               "truncated": content[:len(content) // 2], "garbage": b"not a cache file\n",
               "empty": b""}[damage]
    path.write_bytes(damaged)
    rebuilt = mass_function(fresh(), builds)
    assert len(builds) == 2
    assert path.read_bytes() == content
    assert cache.read_entry(path) is not None
    assert float(rebuilt(np.zeros(10))[0]) == 0.0


def test_cache_directory_comes_from_the_environment(cache_dir, tmp_path, monkeypatch):
    """STATICDYN_CACHE_DIR places the cache; unset, it is $XDG_CACHE_HOME/staticdyn, else
    ~/.cache/staticdyn (only the path is computed here, nothing is written there)."""
    mass_function(fresh(), [])
    assert cache.cache_directory() == cache_dir
    assert entries(cache_dir)
    monkeypatch.delenv(cache.CACHE_DIR_VARIABLE)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_directory() == tmp_path / "xdg" / "staticdyn"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_directory() == tmp_path / "home" / ".cache" / "staticdyn"


def test_disabled_cache_builds_every_time_and_writes_nothing(cache_dir, monkeypatch):
    """STATICDYN_CACHE=0: every process (every Model object) builds; no file is written."""
    monkeypatch.setenv(cache.CACHE_VARIABLE, "0")
    builds: list = []
    mass_function(fresh(), builds)
    mass_function(fresh(), builds)
    assert len(builds) == 2
    assert not cache_dir.exists()


def test_cache_command_reports_and_clears(cache_dir, capsys):
    """``staticdyn cache`` says where the cache is and what it holds; ``--clear`` empties it."""
    mass_function(fresh(), [])
    assert main(["cache"]) == 0
    assert str(cache_dir) in capsys.readouterr().out
    assert main(["cache", "--clear"]) == 0
    assert "removed 1 files" in capsys.readouterr().out
    assert not entries(cache_dir)


def test_old_code_version_folders_are_pruned(cache_dir):
    """Another code version's folder, untouched for PRUNE_AFTER_DAYS, goes when this version
    writes its first entry; a recent one stays."""
    old = cache_dir / "functions" / "0123456789abcdef"
    recent = cache_dir / "functions" / "fedcba9876543210"
    for folder in (old, recent):
        folder.mkdir(parents=True)
        (folder / "entry.casadi").write_text("x")
    stale = time.time() - (cache.PRUNE_AFTER_DAYS + 1) * 86400
    os.utime(old, (stale, stale))
    mass_function(fresh(), [])
    assert not old.exists() and recent.exists()


def test_static_optimization_on_cached_functions_is_identical(cache_dir):
    """The built-in trial solved with functions built here and with the same functions loaded
    from the cache (a second Model object): the same numbers, bit for bit."""
    from staticdyn.io.trials import load_trial
    from staticdyn.static.solve import static_optimization

    trial = load_trial("subject01_walk1")

    def solve():
        return static_optimization(fresh("subject01_gait2354"), trial.coordinates,
                                   loads=trial.external_loads, reserves=trial.reserves,
                                   lowpass=6, start=0.5, end=1.6)
    built = solve()
    assert len(entries(cache_dir)) >= 4  # paths, force factors, kinematics, dynamics, ...
    loaded = solve()
    assert np.array_equal(built.activations.to_numpy(), loaded.activations.to_numpy())
    assert np.array_equal(built.data.moment_arms, loaded.data.moment_arms)
    assert np.array_equal(built.target_moments.to_numpy(), loaded.target_moments.to_numpy())


@pytest.fixture
def compiled_kinematics(cache_dir, monkeypatch):
    """The forward kinematics of gait2354 (1 828 SX instructions) compiled in this process."""
    if compiled.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv(compiled.COMPILE_VARIABLE, "wait")
    function = forward_kinematics_function(fresh("gait2354"))
    key = registered_key(function)
    assert compiled.compiled_function(function, key) is not None
    return function, key


def test_compiled_function_evaluates_exactly_as_casadi(compiled_kinematics):
    """evaluate_frames through the compiled library and through CasADi's virtual machine:
    the same numbers, bit for bit (IEEE arithmetic, no contraction, the same libm)."""
    function, key = compiled_kinematics
    q = np.random.default_rng(3).uniform(-1.5, 1.5, (150, function.size1_in(0)))
    ours = evaluate_frames(function, q)
    reference = [np.asarray(v).T for v in dense_function(function).map(150)(q.T)]
    for a, b in zip(ours, reference, strict=True):
        assert np.array_equal(a, b)
    library, checksum, _, _ = compiled.compiled_paths(key)
    assert library.exists() and checksum.exists()


def test_damaged_library_is_removed_and_not_loaded(compiled_kinematics):
    """A compiled library that does not match its checksum is deleted, never loaded."""
    _, key = compiled_kinematics
    library, checksum, _, _ = compiled.compiled_paths(key)
    content = bytearray(library.read_bytes())
    content[len(content) // 2] ^= 0xFF
    # a new file in its place, as a damaged download or copy would be: writing into the file
    # itself would change the pages of the library this process already has loaded (the
    # fixture's), and crash it at exit
    damaged = library.with_name(library.name + ".damaged")
    damaged.write_bytes(bytes(content))
    os.replace(damaged, library)
    assert compiled.load_compiled(key) is None
    assert not library.exists() and not checksum.exists()


def test_failed_compilation_is_recorded_and_not_retried(cache_dir, monkeypatch):
    """A compiler that fails leaves a ``.failed`` record and no library; the function is then
    evaluated by CasADi."""
    monkeypatch.setenv(compiled.COMPILE_VARIABLE, "wait")
    monkeypatch.setenv("CC", "false")
    function = forward_kinematics_function(fresh("gait2354"))
    key = registered_key(function)
    assert compiled.compile_entry(function, key) is False
    library, _, failed, lock = compiled.compiled_paths(key)
    assert failed.exists() and not library.exists() and not lock.exists()


def test_background_compilation_installs_the_library(cache_dir, monkeypatch):
    """By default the first use starts a low-priority compiler process and goes on with
    CasADi; the library appears in the cache for later evaluations."""
    if compiled.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv(compiled.COMPILE_VARIABLE, "background")
    function = forward_kinematics_function(fresh("gait2354"))
    key = registered_key(function)
    assert compiled.compiled_function(function, key) is None  # started, not waited for
    library, _, failed, lock = compiled.compiled_paths(key)
    deadline = time.monotonic() + 240
    while lock.exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not failed.exists() and library.exists()
    assert compiled.load_compiled(key) is not None
