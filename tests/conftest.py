import functools
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

import forceimpedance as fi

# Hypothesis profiles. ``ci`` (the default): 30 examples a test (no more than any test had
# before the profiles), a fixed set (derandomized, no example database: every run tests the
# same cases, and a failure found elsewhere is not replayed), no deadline (the first example
# of a test may compile a kernel). ``thorough``: random, 500 examples a test, the example
# database on, for a long local run: HYPOTHESIS_PROFILE=thorough pytest ... A test whose
# examples are far cheaper than the others' scales the profile's count (test_properties.py).
settings.register_profile("ci", max_examples=30, derandomize=True, database=None, deadline=None)
settings.register_profile("thorough", max_examples=500, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# Ctrl-C as at a terminal. A shell starts a background job (``.ci/run &``, nohup) with
# SIGINT ignored, Python then installs no KeyboardInterrupt handler, and the processes the
# tests start inherit the ignored signal: fic rightly keeps a signal it was started without
# (tests/test_attack.py), so the tests of what an interrupt does would test nothing there.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# The paper's translational gains (section 4) and environment.
MD, BD, KD, KE = 200.0, 1.2e4, 1.8e5, 2e6


#: A one-case 1-dof benchmark suite (a soft surface, a short run) for the compare command's
#: tests; append more [[case]] tables to it.
TINY_SUITE = (
    'name = "tiny"\n[defaults]\nstiffness = 2e6\nsurface_position = 0.0\nstart = -0.002\n'
    "approach_speed = 0.01\ndepth = 0.0005\nfd = 50.0\nnoise = 0.1\nretract_at = 1.0\n"
    "duration = 1.4\nsteady = [0.8, 0.95]\n"
    '[[case]]\nname = "soft"\nstiffness = 2e5\n'
)


@pytest.fixture
def short_case2(tmp_path):
    """case2 cut to 6 s (force phase 5-6 s), as a scenario file: each sweep point of it runs
    in a fraction of a second (tests/test_sweep.py, tests/test_commit.py)."""
    from forceimpedance.studies.scenario import scenario_dir

    text = (scenario_dir() / "case2.toml").read_text()
    text = text.replace("duration = 20.0", "duration = 6.0")
    text = text.replace("force_phase = [5.0, 13.0]", "force_phase = [5.0, 6.0]")
    path = tmp_path / "short.toml"
    path.write_text(text)
    return path


@pytest.fixture
def paper_axis():
    return fi.Impedance(MD, BD, KD)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@functools.cache
def _rcid(name, overrides):
    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    sc = scenario.load(name)
    if overrides:
        sc = sc.with_overrides(list(overrides))
    run = sc.build()
    return simulate_rcid(run), run, sc


@functools.cache
def _rcid_metrics(name, overrides):
    from forceimpedance.studies.metrics import scenario_metrics

    res, run, sc = _rcid(name, overrides)
    return scenario_metrics(res, run, sc.data["metrics"])


@pytest.fixture(scope="session")
def rcid_run():
    """``rcid_run(name, *overrides, metrics=True) -> (result, run, metrics)``: a registered
    RCID scenario (``--set``-style overrides), simulated once per session for each distinct
    (name, overrides) and shared by every test that asks for it (a run is deterministic:
    same seed, same bits). ``metrics=False`` (e.g. a run cut shorter than the scenario's
    metric windows) gives None for the metrics. Treat the results as read-only."""

    def get(name, *overrides, metrics=True):
        res, run, _ = _rcid(name, tuple(overrides))
        return res, run, (_rcid_metrics(name, tuple(overrides)) if metrics else None)

    return get


# -- the RCID loop compiled beside the session -----------------------------------------------
#: The process compiling the RCID loop into numba's cache (tests/_prewarm.py), or None.
_PREWARM: subprocess.Popen | None = None
#: The environment variable naming the lock file the session's processes wait on while the
#: loop compiles (held exclusively by the process that started tests/_prewarm.py).
_LOCK_ENV = "FORCEIMPEDANCE_PREWARM_LOCK"


def _hold_lock_while(proc, path):
    """Hold an exclusive lock on ``path`` until ``proc`` ends (in a thread of this process):
    pytest-xdist's workers, started after this, wait for it before their first RCID run."""
    import fcntl
    import threading

    fd = os.open(path, os.O_CREAT | os.O_RDWR)
    fcntl.flock(fd, fcntl.LOCK_EX)

    def release():
        proc.wait()
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)

    threading.Thread(target=release, daemon=True).start()


def _wait_for_lock(path, timeout=600.0):
    """Wait until the lock on ``path`` is free (at most ``timeout`` s; then go on)."""
    import fcntl
    import time

    fd = os.open(path, os.O_CREAT | os.O_RDWR)
    try:
        end = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
                return
            except BlockingIOError:
                if time.monotonic() > end:
                    return
                time.sleep(0.2)
    finally:
        os.close(fd)


def pytest_sessionstart(session):
    """Start tests/_prewarm.py (FORCEIMPEDANCE_PREWARM=0: not) and make the first RCID run
    of this process, and of each pytest-xdist worker, wait for it (a file lock; the workers
    do not start a compilation of their own)."""
    global _PREWARM
    if os.environ.get("FORCEIMPEDANCE_PREWARM", "1") == "0":
        return
    import forceimpedance.sim.rcid as rcid
    from forceimpedance.kernels.jit import HAVE_NUMBA

    if not HAVE_NUMBA:
        return
    lock = os.environ.get(_LOCK_ENV)
    if lock is None:  # the session's first process: start the compilation
        import tempfile

        script = Path(__file__).with_name("_prewarm.py")
        _PREWARM = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.DEVNULL,
                                    stderr=subprocess.DEVNULL)  # fmt: skip
        lock = str(Path(tempfile.gettempdir()) / f"forceimpedance-prewarm-{os.getpid()}.lock")
        _hold_lock_while(_PREWARM, lock)
        os.environ[_LOCK_ENV] = lock
    real = rcid.launch

    def launch(kernel, *args):
        if kernel is rcid.sk.run_loop_batch:
            rcid.launch = real  # once
            if _PREWARM is not None:
                try:
                    _PREWARM.wait(timeout=600)
                except subprocess.TimeoutExpired:
                    pass
            else:
                _wait_for_lock(lock)
        return real(kernel, *args)

    rcid.launch = launch


def pytest_sessionfinish(session, exitstatus):
    if _PREWARM is not None and _PREWARM.poll() is None:
        _PREWARM.kill()
        _PREWARM.wait()
    lock = os.environ.get(_LOCK_ENV)
    if _PREWARM is not None and lock:
        Path(lock).unlink(missing_ok=True)
