"""Tests that need OpenSim: marked ``@pytest.mark.opensim`` (or calling
:func:`opensim_reference.skip_without_opensim`), skipped without it, failed without it when
``STATICDYN_REQUIRE_OPENSIM=1`` (``make test``, CI)."""

from __future__ import annotations

import os
import shutil
import tempfile

import pytest
from opensim_reference import opensim_required, skip_without_opensim

# The tests never touch the user's cache (~/.cache/staticdyn): one temporary cache for the
# session (its subprocesses included), and no compiler runs unless a test asks for them
# (tests/test_cache.py). Set in the environment before the tests import staticdyn.
_SESSION_CACHE = tempfile.mkdtemp(prefix="staticdyn-test-cache-")
os.environ["STATICDYN_CACHE_DIR"] = _SESSION_CACHE
os.environ.setdefault("STATICDYN_COMPILE", "off")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "opensim: needs OpenSim 4.6 (skipped without it; failed without it when "
                   "STATICDYN_REQUIRE_OPENSIM=1)")


def pytest_unconfigure(config: pytest.Config) -> None:
    shutil.rmtree(_SESSION_CACHE, ignore_errors=True)


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    """Before the fixtures of an ``opensim``-marked test: skip or fail without OpenSim."""
    if item.get_closest_marker("opensim") is not None:
        skip_without_opensim()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """When OpenSim is required, a skip that names OpenSim (one not going through
    :func:`skip_without_opensim`) fails the test all the same."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and opensim_required() and isinstance(report.longrepr, tuple) \
            and "opensim" in str(report.longrepr[2]).lower() and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"{report.longrepr[2]} ({item.nodeid}); OpenSim is required here"
