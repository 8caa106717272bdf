"""One JAX compilation cache for the test session, shared by every process it starts.

The suite runs the same programs (a batch of a given size on given maps) in several
processes: the two pytest-xdist workers and the command lines that tests start
(``mjxbot tune`` interrupted and resumed, several ranks of a distributed run). The
session's first process makes an empty folder for JAX's persistent compilation cache,
which the workers and every subprocess inherit through the environment, so a program is
compiled once per session rather than once per process; the folder is removed when the
session ends, so every run of the suite starts cold and compiles everything it runs once.
A cache folder set by the user is left as it is.

The tests run with the XLA options of mjxbot's commands (`mjxbot.runtime`), so that
they check what a user runs.
"""

from __future__ import annotations

import os
import shutil
import tempfile

import pytest

from mjxbot import runtime

CACHE_DIR = "JAX_COMPILATION_CACHE_DIR"
# Every program is worth keeping: most of a command line's start-up is small programs.
MIN_COMPILE_TIME = "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"
_MADE = pytest.StashKey[str]()  # the folder this process made


def pytest_configure(config):
    runtime.apply_xla_options(os.environ)  # before any JAX work; workers inherit it
    if os.environ.get(CACHE_DIR):  # a worker of this session, or the user's own cache
        return
    folder = tempfile.mkdtemp(prefix="mjxbot-tests-jax-cache-")
    os.environ[CACHE_DIR] = folder
    os.environ.setdefault(MIN_COMPILE_TIME, "0")
    config.stash[_MADE] = folder


def pytest_unconfigure(config):
    folder = config.stash.get(_MADE, None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)
        del os.environ[CACHE_DIR]



@pytest.fixture(scope="session")
def twin_builds(tmp_path_factory):
    """Where the session keeps the C++ twins it compiles (`mjxbot.parity.compile_twin`
    names each by its inputs' contents, so each twin is compiled once), shared by the
    pytest-xdist workers of one session."""
    base = tmp_path_factory.getbasetemp()
    return (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "twins"


@pytest.fixture(scope="session")
def twin_exe(twin_builds):
    """The parity harness of a controller's twin (or of another `Twin`), compiled once
    a session; skips without g++."""
    from toolcheck import program_or_skip

    from mjxbot import parity

    def compiled(controller, twin=None):
        program_or_skip("g++", "the C++ twin cannot be compiled to compare it with the JAX "
                        "controller")
        return parity.compile_twin(twin or controller.twin(), twin_builds)

    return compiled
