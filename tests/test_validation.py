"""Bad input: one-line errors naming the parameter, its value and what is allowed."""

import subprocess
import sys

import pytest

import forceimpedance as fi

NAN = float("nan")
INF = float("inf")

BAD = [
    (lambda: fi.Impedance(-200.0, 1.2e4, 1.8e5), r"Md must be > 0, got -200\.0"),
    (lambda: fi.Impedance(200.0, 0.0, 1.8e5), r"Bd must be > 0, got 0\.0"),
    (lambda: fi.Impedance(200.0, 1.2e4, -3.0), r"Kd must be >= 0 \(0: no stiffness\), got -3\.0"),
    (lambda: fi.Impedance(200.0, 1.2e4, NAN), r"Kd must be finite, got nan"),
    (lambda: fi.Impedance(200.0, INF, 1.0), r"Bd must be finite, got inf"),
    (lambda: fi.Impedance([1, 2, -1], 1.0, 1.0), r"Md\[2\] must be > 0, got -1\.0"),
    (lambda: fi.Impedance([1] * 7, 1.0, 1.0), r"Md must have 1 to 6 axis values, got 7"),
    (lambda: fi.Impedance([1, 1], [1, 1, 1], 1.0), r"Md has 2 axis values, expected 1 or 3"),
    (lambda: fi.Impedance("a", 1.0, 1.0), r"Md must be a real number, got 'a'"),
    (lambda: fi.ForceLoop(0.0), r"KF must be > 0 \(on at least one axis; 0 on an axis: no "
     r"force loop there\), got 0\.0"),
    (lambda: fi.ForceLoop(-1.0), r"KF must be >= 0 \(0: no force loop on that axis\), "
     r"got -1\.0"),
    (lambda: fi.ForceLoop(40.0, -0.5), r"alpha must be >= 0, got -0\.5"),
    (lambda: fi.ElasticSurface(0.0), r"Ke must be > 0, got 0\.0"),
    (lambda: fi.ElasticSurface(-2e6), r"Ke must be > 0, got -2000000\.0"),
    (lambda: fi.ElasticSurface(2e6, NAN), r"xe must be finite, got nan"),
    (lambda: fi.ElasticSurface(2e6, 0.0, -1.0), r"Ce must be >= 0, got -1\.0"),
    (lambda: fi.Rates(0.0), r"plant_dt must be > 0, got 0\.0"),
    (
        lambda: fi.Rates(1e-4, 3.3e-4, 6.6e-4),
        r"inner_dt \(0\.00033 s\) must be a whole multiple of plant_dt \(0\.0001 s\)",
    ),
    (
        lambda: fi.InnerLoop("third_order"),
        r"inner_loop must be one of ideal, first_order, second_order, got 'third_order'",
    ),
    (lambda: fi.InnerLoop("second_order", -400.0), r"inner_bandwidth must be > 0, got -400\.0"),
    (
        lambda: fi.ForceImpedanceController(0.0, fi.paper_impedance(1)),
        r"period must be > 0, got 0\.0",
    ),
    (
        lambda: fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=NAN),
        r"KF must be finite, got nan",
    ),
    (
        lambda: fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), form="fig6"),
        r"form must be 'fig4' or 'fig5', got 'fig6'",
    ),
    (lambda: fi.Waypoints((0.0, 0.0), (1.0, 2.0)), r"times must increase strictly"),
    (lambda: fi.paper_impedance(7), r"n_axes must be in 1\.\.6, got 7"),
]


@pytest.mark.parametrize("make, message", BAD)
def test_bad_input_is_a_parameter_error(make, message):
    with pytest.raises(fi.ParameterError, match=message) as info:
        make()
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)  # ParameterError is a ValueError


def test_analysis_rejects_bad_values():
    from forceimpedance import analysis as an

    with pytest.raises(fi.ParameterError, match=r"Ke must be > 0, got -1\.0"):
        an.kf_bound_eq16(200.0, 1.2e4, 1.8e5, -1.0)
    with pytest.raises(fi.ParameterError, match=r"KF must be > 0, got 0\.0"):
        an.closed_loop_equal(fi.paper_impedance(1), 0.0, 2e6)
    with pytest.raises(fi.ParameterError, match=r"fd must be >= 0, got -1\.0"):
        an.static_force(0.0, 1.8e5, -1.0, 0.25)


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "forceimpedance.cli", *args], capture_output=True, text=True
    )


# each case is a fresh interpreter (about 1.7 s, most of it importing numba): two in the
# default run, the rest with the long studies (`slow`); all of them run in-process below
_SLOW = pytest.mark.slow


_CASES = [
    (["stability", "--Kd", "-3"], "Kd must be > 0 (Kx and Kf default to it; the force "
     "loop needs Kx > 0 and Kf > 0: its limit acts through Kx, it integrates fe / Kf), "
     "got -3.0"),
    pytest.param(["stability", "--Ke", "0"], "Ke must be > 0, got 0.0", marks=_SLOW),
    pytest.param(["stability", "--KF", "nan"], "KF must be finite, got nan", marks=_SLOW),
    pytest.param(["stability", "--Mf", "-1"], "Mf must be > 0, got -1.0", marks=_SLOW),
    pytest.param(
        ["stability", "--inner-bandwidth", "-1", "--inner-loop", "first_order"],
        "inner_bandwidth must be > 0, got -1.0", marks=_SLOW,
    ),
    pytest.param(
        ["demo", "--out", "OUT", "--plant-dt", "3e-4"],
        "inner_dt (0.001 s) must be a whole multiple of plant_dt (0.0003 s)", marks=_SLOW,
    ),
    pytest.param(["demo", "--out", "OUT", "--alpha", "-1"], "alpha must be >= 0, got -1.0",
                 marks=_SLOW),
    (["demo", "--out", "OUT", "--fd", "-10"], "fd must be >= 0, got -10.0 N at t=0 s"),
]


@pytest.mark.parametrize("args, message", _CASES)
def test_cli_bad_input_one_line_no_traceback(tmp_path, args, message):
    args = [str(tmp_path) if a == "OUT" else a for a in args]
    proc = run_cli(*args)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines == [f"fic: error: {message}"]


@pytest.mark.parametrize(
    "args, message", [c.values if hasattr(c, "values") else c for c in _CASES]
)
def test_cli_bad_input_one_line_in_process(tmp_path, capsys, args, message):
    """The same cases through ``main`` in this interpreter (milliseconds each): exit 2 and
    the one line."""
    from forceimpedance.cli import main

    args = [str(tmp_path) if a == "OUT" else a for a in args]
    assert main(args) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert lines == [f"fic: error: {message}"]
