"""The zero-allocation controller step (Controller.realtime_step) and the real-time check
(forceimpedance.studies.rt_check, fic rt-check): same bits as Controller.step, no
allocation for any law, a check that sees an allocation when there is one, the C core's
step beside the Python one (built on demand, once per module, into a temporary cache),
the command's output and its bad input."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.cli import main
from forceimpedance.controllers import (
    F_ACT_SAT,
    F_DROPOUT,
    F_INVALID,
    F_STALE,
    build_controller,
)
from forceimpedance.controllers.base import Controller
from forceimpedance.kernels.jit import HAVE_NUMBA
from forceimpedance.studies import rt_check

# the package's laws (other test modules register laws of their own in the same process;
# the check of those is not what these tests are about, and the C core has only these)
LAWS = tuple(name for name in fi.laws.names() if name in fi.laws.BUILTIN)
STEPS = 5_000

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="the interpreter allocates")
HAVE_C_TOOLS = all(shutil.which(t) for t in ("cmake", "gcc", "g++"))
needs_c_tools = pytest.mark.skipif(not HAVE_C_TOOLS, reason="no cmake, gcc or g++ (CI has them)")


@pytest.fixture(scope="module", autouse=True)
def _c_cache(tmp_path_factory):
    """rt-check's on-demand build of the C core into this module's own cache folder (built
    once here, not in the user's cache)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("cache")))
        yield


@pytest.fixture(scope="module")
def check():
    return rt_check.run(laws=LAWS, steps=STEPS)


@pytest.fixture(scope="module")
def frames6():
    return rt_check.contact_frames(6)


@needs_numba
def test_no_law_allocates_on_the_realtime_path(check):
    assert [(c.law, c.n_axes) for c in check.checks] == [(law, n) for n in (1, 6)
                                                         for law in LAWS]  # fmt: skip
    for c in check.checks:
        assert c.alloc_steps == STEPS and c.steps == STEPS
        assert c.alloc_peak_bytes == 0 and c.alloc_retained_bytes == 0, c
        assert c.zero_alloc
    assert check.zero_alloc and check.compiled
    # the plain step, for comparison, does allocate (its argument checks)
    assert check.plain_step_alloc_peak_bytes > 0


def test_the_result_has_its_named_fields(check):
    assert check.clock == "thread_time_ns" and check.clock_resolution_ns > 0
    assert 0 < check.clock_overhead_ns < 1e5
    assert check.gc_full_ms > 0 and check.gc_tracked_objects > 1000
    assert "1-dof contact run" in check.inputs
    for c in check.checks:
        assert 0 < c.median_ns <= c.p99_ns <= c.p999_ns <= c.max_ns
        assert c.median_ns < 1e6  # a step is microseconds, not a millisecond
        assert 0 < c.mean_ns <= c.max_ns
    d = json.loads(json.dumps(check.as_dict()))
    assert d["zero_alloc"] == check.zero_alloc
    assert set(d["checks"][0]) == {"law", "n_axes", "steps", "median_ns", "p99_ns", "p999_ns",
                                   "max_ns", "mean_ns", "alloc_steps", "alloc_retained_bytes",
                                   "alloc_peak_bytes", "zero_alloc"}  # fmt: skip


@needs_c_tools
def test_the_c_step_is_timed_beside_the_python_step(check, capsys):
    """The C core's step of every law at 1 and 6 axes (the same gains and inputs, blocks of
    1000 steps timed in C): a median per row, below the Python step's; the note says how;
    the command's table has the column and the JSON the records."""
    assert {(c.law, c.n_axes) for c in check.c_checks} == {(c.law, c.n_axes)
                                                           for c in check.checks}  # fmt: skip
    for c in check.c_checks:
        assert c.steps == STEPS and c.block_len == rt_check.C_BLOCK
        assert c.median_ns > 0.0 and check.c_median_ns(c.law, c.n_axes) == c.median_ns
        py = next(p for p in check.checks if (p.law, p.n_axes) == (c.law, c.n_axes))
        assert c.median_ns < py.median_ns, (c, py)  # compiled C, no interpreter around it
    assert check.c_note.startswith("C step: the C99 core") and "\n" not in check.c_note
    d = json.loads(json.dumps(check.as_dict()))
    assert len(d["c_checks"]) == len(check.checks) and d["c_note"] == check.c_note
    assert set(d["c_checks"][0]) == {"law", "n_axes", "steps", "block_len", "median_ns"}
    assert main(["rt-check", "--steps", "200", "--laws", "force_impedance_adaptive"]) == 0
    text = capsys.readouterr().out
    assert "C median" in text.splitlines()[1] and "C step: the C99 core" in text
    row = next(ln for ln in text.splitlines() if ln.startswith("force_impedance_adaptive"))
    assert float(row.split()[7]) > 0.0  # the C column, in us


def test_without_the_c_core_one_line_says_why(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(rt_check, "C_DIR", tmp_path / "no_c")
    got = rt_check.run(laws=["hybrid"], steps=100, axes=(1,))
    assert got.c_checks == () and got.c_median_ns("hybrid", 1) is None
    assert got.c_note == "C step: not timed: the C core's sources (c/ of a source checkout) " \
                         "are not here."  # fmt: skip
    assert main(["rt-check", "--steps", "100", "--laws", "hybrid", "--no-c"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-1] == "C step: not timed (not asked for)."
    assert lines[2].split()[7] == "-"


def test_the_inputs_are_a_contact_with_noise(frames6):
    x, v, fe, xd, vd, ad, fd, health = (frames6[:, i, :] for i in range(8))
    assert frames6.shape == (1500, 8, 6) and frames6.flags.c_contiguous
    assert fe[:, 0].max() > 50.0 and np.mean(fe[:, 0] > 1.0) > 0.3  # in contact, pressed
    assert np.std(np.diff(fe[-200:, 0])) > 0.1  # the sensor's noise off the surface
    assert np.all(fd == 50.0) and np.all(health == 0.0)
    assert not np.array_equal(x[:, 0], x[:, 1])  # the axes are shifted copies
    assert np.array_equal(np.roll(x[:, 0], -250), x[:, 1])


class _Allocating:
    """A stepper that allocates one small list per step around a zero-allocation one."""

    def __init__(self, step):
        self.step, self.kept = step, None

    def __call__(self):
        self.kept = [0.0]
        self.step()


@needs_numba
def test_the_check_sees_an_allocation(monkeypatch, frames6):
    """The same measurement on a path that allocates 56 bytes per step (freed at the
    next), and on the plain Controller.step: both are caught."""
    ctrl = build_controller("force_impedance", 2e-3, fi.paper_impedance(6))
    cur = np.zeros(frames6.shape[1:])
    step = ctrl.realtime_step(*cur)
    assert rt_check.measure_allocations(step, frames6, cur, 3000) == (0, 0)
    kept, peak = rt_check.measure_allocations(_Allocating(step), frames6, cur, 3000)
    assert peak > 0
    rows = tuple(cur)
    assert rt_check.measure_allocations(lambda: ctrl.step(*rows), frames6, cur, 3000)[1] > 0
    # through the whole check: a realtime_step that allocates is reported so
    original = Controller.realtime_step
    monkeypatch.setattr(Controller, "realtime_step",
                        lambda self, *a: _Allocating(original(self, *a)))  # fmt: skip
    c = rt_check.check_law("hybrid", 6, steps=2000, frames=frames6)
    assert not c.zero_alloc and c.alloc_peak_bytes > 0


@pytest.mark.parametrize("law", LAWS)
def test_realtime_step_is_step_bit_for_bit(law, frames6):
    """Over the contact's inputs with NaN, stale and saturated samples: the same outputs
    and state after every step as Controller.step, into the controller's own output or a
    caller's rows."""
    rng = np.random.default_rng(3)
    a = build_controller(law, 2e-3, fi.paper_impedance(6))
    b = build_controller(law, 2e-3, fi.paper_impedance(6))
    c = build_controller(law, 2e-3, fi.paper_impedance(6))
    cur = np.zeros((8, 6))
    rows = np.zeros((6, 4))
    step_b = b.realtime_step(*cur)
    step_c = c.realtime_step(*cur, out=rows)
    seen = 0
    for i, frame in enumerate(frames6[:600]):
        frame = frame.copy()
        if i % 37 == 5:
            frame[0, rng.integers(6)] = np.nan
        if i % 11 == 3:
            frame[7, rng.integers(6)] = F_STALE
        if 200 <= i < 215:
            frame[7, 2] = F_STALE  # a dropout beyond max_age: the safe stop
        if i % 53 == 7:
            frame[7, :] = 8.0  # actuator saturated
        out = a.step(*frame).copy()
        seen |= int(np.bitwise_or.reduce(out.fault))
        np.copyto(cur, frame)
        step_b()
        step_c()
        got = b.output
        assert np.array_equal(got.acc_ref, out.acc_ref), (law, i)
        assert np.array_equal(got.x_ref, out.x_ref) and np.array_equal(got.v_ref, out.v_ref)
        assert np.array_equal(got.fault, out.fault)
        for j, name in enumerate(("acc_ref", "x_ref", "v_ref")):  # the caller's rows
            assert np.array_equal(rows[:, j], getattr(out, name)), (law, i, name)
        assert np.array_equal(rows[:, 3], out.fault)
        assert np.array_equal(b.state_array, a.state_array), (law, i)
    assert seen == F_INVALID | F_STALE | F_ACT_SAT | F_DROPOUT  # every fault exercised


def test_realtime_step_follows_reset_and_new_params():
    ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    ref = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    x, v, fe, xd, vd, ad, fd, h = (np.zeros(1) for _ in range(8))
    fe[:], xd[:], fd[:] = 80.0, 2e-3, 50.0
    step = ctrl.realtime_step(x, v, fe, xd, vd, ad, fd, h)
    for _ in range(20):
        step()
        ref.step(x, v, fe, xd, vd, ad, fd, h)
    assert ctrl.state.u_push[0] < 0.0
    ctrl.reset()
    ref.reset()
    p = ctrl.params.copy()
    p["Kx"] = 9e4
    ctrl.params = p
    ref.params = p
    step()
    out = ref.step(x, v, fe, xd, vd, ad, fd, h)
    assert np.array_equal(ctrl.output.acc_ref, out.acc_ref)
    assert np.array_equal(ctrl.state_array, ref.state_array)


@pytest.mark.parametrize(("arrays", "message"), [
    ({"x": np.zeros(5)}, r"x must be a float64 C-contiguous array of shape \(6,\).*got float64 "
                         r"\(5,\)"),
    ({"fe": np.zeros(6, dtype=np.float32)}, r"fe must be .*got float32 \(6,\)"),
    ({"health": np.zeros(12)[::2]}, r"health must be .*not C-contiguous"),
    ({"xd": [0.0] * 6}, r"xd must be .*got list"),
    ({"out": np.zeros((6, 3))}, r"out must be .*shape \(6, 4\).*got float64 \(6, 3\)"),
])  # fmt: skip
def test_realtime_step_refuses_arrays_it_cannot_step_on(arrays, message):
    ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(6), KF=40.0)
    names = ("x", "v", "fe", "xd", "vd", "ad", "fd", "health")
    args = {n: np.zeros(6) for n in names} | arrays
    with pytest.raises(fi.ParameterError, match=message):
        ctrl.realtime_step(**args)


def test_fic_rt_check_json_and_text(capsys):
    assert main(["rt-check", "--steps", "200", "--laws", "force_impedance", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [(c["law"], c["n_axes"], c["steps"]) for c in d["checks"]] == [
        ("force_impedance", 1, 200), ("force_impedance", 6, 200)]  # fmt: skip
    assert d["clock"] == "thread_time_ns"
    assert main(["rt-check", "--steps", "2e2", "--laws", "hybrid"]) == 0
    text = capsys.readouterr().out
    assert "not wall-clock jitter" in text and "gc.freeze()" in text
    assert text.count("hybrid") >= 2 and " 200 " in text


@pytest.mark.parametrize(("args", "words"), [
    (["--steps", "10"], ["--steps", "[100, 1e8]", "'10'"]),
    (["--steps", "150.5"], ["--steps", "integer", "'150.5'"]),
    (["--steps", "nan"], ["--steps", "'nan'"]),
    (["--steps", "abc"], ["--steps", "'abc'"]),
    (["--laws", "force_impedance,pid"], ["law must be one of", "force_impedance", "'pid'"]),
    (["--laws", ","], ["--laws", "law names", "','"]),
])  # fmt: skip
def test_fic_rt_check_bad_input(args, words, capsys):
    try:
        status = main(["rt-check", *args])
    except SystemExit as exc:  # the parser's errors (fic: error: ... and exit 2)
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("fic: error: ") and "Traceback" not in err
    for w in words:
        assert w in lines[0], lines[0]


def test_run_refuses_bad_arguments():
    with pytest.raises(fi.ParameterError, match=r"steps must be an integer in \[100, 1e8\], "
                                                r"got 50"):  # fmt: skip
        rt_check.run(steps=50)
    with pytest.raises(fi.ParameterError, match=r"axes must be integers in 1\.\.6, got 7"):
        rt_check.run(steps=100, axes=(7,))
