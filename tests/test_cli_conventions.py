"""The command line's conventions: the --help examples run, -q/-v, progress only where it
helps, fic reproduce --case, provenance of sweeps and comparisons, the compilation timed
apart, sweep figures with units and log axes, and a fuzz test over the command line."""

import csv
import io
import json
import os
import shlex
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import forceimpedance as fi
from forceimpedance.cli import EXAMPLES, build_parser, main
from forceimpedance.cli import _common as common

from .conftest import TINY_SUITE

REPO = Path(__file__).resolve().parents[1]


def _examples():
    lines = [ln.strip() for ln in EXAMPLES.splitlines() if ln.strip().startswith("fic ")]
    return [shlex.split(ln.split("#")[0])[1:] for ln in lines]


def test_help_shows_the_examples_and_the_exit_statuses(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert "examples:" in text and "fic reproduce --case 2" in text
    assert "3 unstable contact" in text and "2 bad input" in text
    assert len(_examples()) >= 5


def test_the_command_line_starts_without_the_heavy_modules():
    # fic --help and every command's parser load neither python-control nor scipy.signal
    # nor matplotlib: the commands import them when they run (a fresh interpreter, since
    # this one has them loaded; the start-up time itself: benchmarks/bench_cli_startup.py)
    code = (
        "import sys, forceimpedance.cli as c\n"
        "p = c.build_parser()\n"
        "sub = next(a for a in p._actions if a.dest == 'command')\n"
        "for cmd in sub.choices.values(): cmd.format_help()\n"
        "print(' '.join(m for m in ('control', 'scipy.signal', 'matplotlib', "
        "'forceimpedance.analysis', 'forceimpedance.studies', 'forceimpedance.plotting') "
        "if m in sys.modules) or 'none')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)  # fmt: skip
    assert out.stdout.strip() == "none"


def test_the_parser_knows_the_analysis_plants():
    # the parser lists the sampled loop's plants without importing the analysis
    from forceimpedance.analysis.loop_model import PLANTS
    from forceimpedance.cli.analysis import LOOP_PLANTS

    assert LOOP_PLANTS == PLANTS


def test_every_help_example_parses():
    # the cheap half in the default run: every example's options exist (the slow test below
    # runs them)
    parser = build_parser()
    for args in _examples():
        assert callable(parser.parse_args(args).func), args


@pytest.mark.slow
def test_every_help_example_runs(tmp_path, monkeypatch, capsys):
    """Each example of ``fic --help`` as it stands (outputs under a temporary folder, the
    example files from the checkout): exit 0, and what it promises is there (12 s)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "examples").symlink_to(REPO / "examples")
    for args in _examples():
        assert main(args) == 0, args
    capsys.readouterr()
    assert (tmp_path / "out/demo/demo.png").exists()
    assert (tmp_path / "out/case2/case2_provenance.json").exists()
    # fic reproduce --case 2: case 2's panels only, its metrics, its provenance
    paper = tmp_path / "out/paper"
    assert sorted(p.name for p in paper.glob("fig6*.png")) == ["fig6d.png", "fig6e.png",
                                                             "fig6f.png"]  # fmt: skip
    m = json.loads((paper / "metrics.json").read_text())
    assert list(m) == ["case2"] and m["case2"]["contact_status"] == "ok"
    assert set(json.loads((paper / "provenance.json").read_text())["scenarios"]) == {"case2"}
    # the example sweep: its last gain is 5x beyond the RCID bound, flagged in the table
    with open(tmp_path / "out/sweep_kf/results.csv", newline="") as fh:
        status = [r["contact_status"] for r in csv.DictReader(fh)]
    assert status[:2] == ["ok", "ok"] and status[-1] != "ok"


def test_quiet_and_verbose(tmp_path, capsys):
    args = ["run", "case2", "--set", "duration=2.0", "--set", "metrics.force_phase=[1.0, 2.0]",
            "--every", "50", "--out", str(tmp_path)]  # fmt: skip
    assert main(["-q", *args]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""
    assert (tmp_path / "case2_metrics.json").exists()  # quiet, not idle
    assert main([*args, "-v"]) == 0  # after the command too
    out = capsys.readouterr().out
    assert "stability check: RCID axis model bound 193.8 1/s" in out
    assert "contact ok (largest force oscillation" in out and "compile_time_s:" in out
    assert "contact_status: ok" in out
    with pytest.raises(SystemExit):
        build_parser().parse_args(["-q", "-v", "scenarios"])  # one or the other


class _Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


def test_progress_only_where_it_helps():
    """A bar (tqdm) on a terminal unless -q; not on a pipe or a log file unless -v, and then
    one plain line per step (no carriage returns in a log)."""
    p = build_parser()
    quiet, normal, verbose = (p.parse_args([*f, "scenarios"]) for f in (["-q"], [], ["-v"]))
    assert common.progress(quiet, _Stream(True)) is None
    assert common.progress(normal, _Stream(False)) is None
    tty = _Stream(True)
    bar = common.progress(normal, tty)
    bar(0, 4, "case1: simulating")
    bar(4, 4, "done")
    assert "case1: simulating" in tty.getvalue()
    log = _Stream(False)
    lines = common.progress(verbose, log)
    lines(1, 4, "case1: figures")
    assert log.getvalue() == "fic: [1/4] case1: figures\n"


def test_compare_and_sweep_write_provenance(tmp_path, capsys):
    suite = tmp_path / "suite.toml"
    suite.write_text(
        TINY_SUITE + '[[case]]\nname = "rcid_short"\nplant = "rcid"\nscenario = "case2"\n'
        'set = ["duration=1.0", "metrics.force_phase=[0.5, 1.0]"]\nsteady = [0.5, 1.0]\n'
        '[[case]]\nname = "rcid_other"\nplant = "rcid"\nscenario = "case2"\n'
        'set = ["duration=1.2", "metrics.force_phase=[0.5, 1.0]"]\nsteady = [0.5, 1.0]\n'
    )
    out = tmp_path / "cmp"
    assert main(["compare", "--suite", str(suite), "--controllers", "force_impedance",
                 "--out", str(out)]) == 0  # fmt: skip
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["forceimpedance"] == fi.__version__ and prov["command"]
    assert prov["cases"]["soft"]["data"]["stiffness"] == 2e5  # defaults merged
    assert prov["cases"]["soft"]["data"]["fd"] == 50.0
    assert prov["cases"]["rcid_short"]["scenario"]["data"]["duration"] == 1.0  # overridden
    assert prov["cases"]["rcid_short"]["scenario"]["data"]["seed"] == 2  # case 2's own
    assert prov["cases"]["rcid_other"]["scenario"]["data"]["duration"] == 1.2  # both kept
    assert prov["controllers"] == ["force_impedance"] and prov["suite"] == str(suite)
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'scenario = "case2"\n[parameters]\n"duration" = [1.0]\n'
        '"metrics.force_phase" = [[0.5, 1.0]]\n"gains.KF" = [20.0, 30.0]\n'
    )
    out = tmp_path / "sw"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1"]) == 0
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["points"] == [{"duration": 1.0, "metrics.force_phase": [0.5, 1.0],
                               "gains.KF": kf} for kf in (20.0, 30.0)]  # fmt: skip
    assert prov["sweep_spec"]["data"]["parameters"]["gains.KF"] == [20.0, 30.0]
    assert prov["scenarios"]["case2"]["data"]["seed"] == 2
    capsys.readouterr()


@pytest.mark.slow
def test_wall_time_excludes_the_compilation(tmp_path):
    """In a fresh process with an empty numba cache (the kernels compile on the first run,
    as on a fresh clone): the first run's wall_time_s is the simulation's own, like the
    second's, and the compilation is compile_time_s (measured: 20-30 s against 30-80 ms of
    simulation for 2 s of case 2; issue 14 saw 31.8 s in wall_time_s)."""
    code = (
        "from forceimpedance.reports.reproduce import run_scenario\n"
        "sets = ['duration=2.0', 'metrics.force_phase=[1.0, 2.0]']\n"
        "a = run_scenario('case2', sets)[3]\n"
        "b = run_scenario('case2', sets)[3]\n"
        "print(a['wall_time_s'], a['compile_time_s'], b['wall_time_s'], b['compile_time_s'])\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600, check=True, env=env).stdout  # fmt: skip
    wall1, compile1, wall2, compile2 = (float(x) for x in out.split())
    assert compile1 > 2.0 and compile2 < 0.5  # compiled once, by the warm-up
    # the first run's own time is that of a warm run (a factor 3 and 50 ms for a loaded
    # machine; the compilation is seconds)
    assert wall1 < 3.0 * wall2 + 0.05


def test_sweep_figure_units_and_log_axes():
    from forceimpedance.plotting.sweep import metric_figure, unit_of

    assert unit_of("surface.stiffness") == "N/m" and unit_of("force_rms_error_pct") == "%"
    assert unit_of("position_excess_max_mm") == "mm" and unit_of("no.such") is None
    table = ((2e5, 1.0, "ok"), (2e6, 2.0, "ok"), (5e6, 300.0, "chatter"))
    rows = [{"surface.stiffness": ke, "force_rms_error_N": e, "contact_status": s}
            for ke, e, s in table]  # fmt: skip
    matplotlib.use("Agg")
    fig = metric_figure(rows, "surface.stiffness", "force_rms_error_N")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "surface.stiffness [N/m]" and ax.get_xscale() == "log"
    assert ax.get_ylabel() == "force_rms_error_N [N]" and ax.get_yscale() == "log"
    assert "unstable contact (contact_status)" in [t.get_text() for t in ax.get_legend().texts]
    lin = metric_figure([{**r, "force_rms_error_N": 1.0 + i} for i, r in enumerate(rows[:2])],
                        "surface.stiffness", "force_rms_error_N")  # fmt: skip
    assert lin.axes[0].get_yscale() == "linear"  # 1 to 2 N: less than a decade
    import matplotlib.pyplot as plt

    plt.close("all")


# -- fuzzing the command line ----------------------------------------------------------
KEYS = ["surface.stiffness", "gains.KF", "gains.Kd", "duration", "seed", "name",
        "rates.plant_dt", "task.fd", "metrics.kind", "controller", "surface.hump_height",
        "task.z", "penetration_limit", "nosuch", "gains", "surface.", ""]  # fmt: skip
VALUES = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e300", "1e-300", "true", '"x"', "[]",
                     "[1, 2]", "{}", "[nan]", '"../x"', "0.05", "2e6", "40", "1e9", "=", ""]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**20, 10**20).map(str),
    st.text(max_size=8),
)  # fmt: skip
# short runs only, so that an accepted input finishes fast (a hang is a failure)
SHORT = ["--set", "duration=0.2", "--set", "metrics.force_phase=[0.0, 0.2]", "--every", "20"]
FILE_TEXT = st.one_of(
    st.sampled_from(["", "x", "[", 'name = "a"\n', "scenario = 1\n", "\xff\xfe", "[[case]]\n",
                     'scenario = "case2"\n[parameters]\nseed = [1]\n',
                     'scenario = "case2"\nmode = "monte_carlo"\nsamples = 2\n'
                     '[parameters]\nseed = {integers = [3, 1]}\n',
                     'plant = "rcid"\nduration = 0.2\n[surface]\nstiffness = -1.0\n',
                     '[[case]]\nname = "c"\nstiffness = "soft"\n']),
    st.text(max_size=60),
)  # fmt: skip


DEMO_OPTIONS = ["--Ke", "--KF", "--fd", "--alpha", "--plant-dt", "--inner-dt",
                "--controller-dt", "--Md", "--Bd", "--Kd", "--Kx", "--Bf", "--inner-bandwidth",
                "--inner-damping"]  # fmt: skip


def _command(draw_args, path):
    kind, a, b, text_arg, option = draw_args
    out = str(Path(path) / "out")
    return {
        "run": ["run", "case2", *SHORT, "--set", f"{a}={b}", "--out", out],
        "run_file": ["run", text_arg, "--set", "duration=0.2", "--out", out],
        "demo": ["demo", option, b, "--inner-loop", "first_order", "--out", out],
        "stability": ["stability", "--json", "--KF", b],
        "sweep": ["sweep", text_arg, "--out", out, "--workers", "1"],
        "compare": ["compare", "--suite", text_arg, "--controllers", "force_impedance",
                    "--out", out],
        "scenarios": ["scenarios", "--show", b],
        "reproduce": ["reproduce", "--case", b, "--out", out, *SHORT[:4]],
        "options": [b, a] if b else [a],
    }[kind]  # fmt: skip


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang


@settings(max_examples=max(2, settings.default.max_examples // 5),
          suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
@given(
    st.tuples(
        st.sampled_from(["run", "run_file", "demo", "stability", "sweep", "compare",
                         "scenarios", "reproduce", "options"]),
        st.sampled_from(KEYS),
        VALUES,
        FILE_TEXT,
        st.sampled_from(DEMO_OPTIONS),
    )
)  # fmt: skip
def test_fuzz_the_command_line(drawn):
    """Any of these inputs ends with exit 0, 2 (bad input) or 3 (unstable contact), a
    one-line error at most and never a traceback, within 60 s (a hang fails)."""
    kind, key, value, text, option = drawn
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "input.toml"
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        args = _command((kind, key, value, str(path), option), tmp)
        err = io.StringIO()
        old = signal.signal(signal.SIGALRM, _alarm)
        signal.alarm(60)
        try:
            sys_stderr, sys.stderr = sys.stderr, err
            try:
                rc = main(args)
            except SystemExit as exc:  # argparse: usage errors (2), --help/--version (0)
                rc = exc.code
            finally:
                sys.stderr = sys_stderr
        except _Hang:
            pytest.fail(f"fic {shlex.join(args)} ran for more than 60 s")
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, old)
        text_err = err.getvalue()
        assert rc in (0, 2, 3), (args, rc, text_err)
        assert "Traceback" not in text_err, (args, text_err)
        errors = [ln for ln in text_err.splitlines() if ln.startswith("fic: error")]
        assert len(errors) <= 1, (args, text_err)
        if rc in (2, 3):
            assert len(errors) == 1 or "fic: warning" in text_err, (args, text_err)
