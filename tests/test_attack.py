"""The adversarial tester's findings of issue 29, turn 3 (causes D, E, F, H, J, K, L, M and
the minor points): each test failed before its fix."""

from __future__ import annotations

import copy
import io
import json
import multiprocessing
import os
import pickle
import re
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.cli import main
from forceimpedance.errors import ParameterError

FIC = [sys.executable, "-m", "forceimpedance.cli"]
REPO = Path(__file__).resolve().parents[1]


def _fic(args, **kw):
    return subprocess.run([*FIC, *args], capture_output=True, text=True, timeout=120, **kw)


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# -- D: errors before the command's body ------------------------------------------------
@pytest.mark.parametrize("args, env, word", [
    (["scenarios"], {"MPLBACKEND": "bogus"}, "MPLBACKEND='bogus'"),
    # numba loads when a kernel first runs (the demo's simulation), and refuses there
    (["demo", "--out", "{tmp}"], {"NUMBA_NUM_THREADS": "0"}, "NUMBA_NUM_THREADS='0'"),
])  # fmt: skip
def test_a_bad_environment_is_one_line_and_exit_2(args, env, word, tmp_path):
    proc = _fic([a.format(tmp=tmp_path / "out") for a in args], env={**os.environ, **env})
    assert proc.returncode == 2, proc.stderr
    line = _one_line(proc.stderr)
    assert line.startswith("fic: error: ") and word in line


def test_a_command_that_runs_no_kernel_does_not_load_numba():
    # fic stability is analysis only: a NUMBA_* variable numba would refuse is not its
    # business (and numba's half second of import is not spent)
    proc = _fic(["stability"], env={**os.environ, "NUMBA_NUM_THREADS": "0"})
    assert proc.returncode == 0, proc.stderr
    assert "verdict: stable" in proc.stdout


def _wait_for(pid: int, library: str, timeout: float = 60.0) -> None:
    """Until the process ``pid`` has mapped ``library`` (a heavy import under way)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            if library in Path(f"/proc/{pid}/maps").read_text():
                return
        except OSError:
            return
        time.sleep(0.002)
    raise AssertionError(f"{library} never loaded")


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs Linux's /proc")
@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupt_while_the_library_loads_is_one_line(signum, status):
    # the signal lands while numpy's compiled core loads (forceimpedance used to import it
    # before fic's handler existed: a KeyboardInterrupt traceback, or SIGTERM's death)
    # the child starts with the default action, as under a terminal, whatever this
    # process's disposition (a background job's SIGINT is ignored, and inherited)
    proc = subprocess.Popen([*FIC, "stability"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signum, signal.SIG_DFL))  # fmt: skip
    _wait_for(proc.pid, "_multiarray_umath")
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    assert _one_line(err).startswith("fic: interrupted")


# -- E: the output streams --------------------------------------------------------------
def test_a_closed_stdout_is_exit_1_without_a_traceback(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdout", None)  # what Python gives for fic ... >&-
    assert main(["stability"]) == 1
    assert capsys.readouterr().err.strip() == ("fic: error: standard output is closed: the "
                                               "command's report was lost")  # fmt: skip
    # the demo writes its files, then its report is lost: exit 1; quiet, nothing is lost
    assert main(["demo", "--out", str(tmp_path / "d")]) == 1
    assert (tmp_path / "d" / "demo_provenance.json").exists()
    assert main(["-q", "demo", "--out", str(tmp_path / "q")]) == 0
    assert sys.stdout is None  # restored


def test_an_unwritable_stdout_is_exit_1(monkeypatch, capsys):
    class Full(io.TextIOBase):
        def write(self, text):
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(sys, "stdout", Full())
    assert main(["stability"]) == 1
    assert capsys.readouterr().err.strip() == ("fic: error: cannot write the standard output: "
                                               "No space left on device")  # fmt: skip


def test_text_the_encoding_cannot_hold_is_escaped(tmp_path, monkeypatch, capsys):
    # PYTHONIOENCODING=ascii and a non-ASCII --out: the paths print with escapes
    raw = io.BytesIO()
    monkeypatch.setattr(sys, "stdout", io.TextIOWrapper(raw, encoding="ascii",
                                                        write_through=True))  # fmt: skip
    out = tmp_path / "d\u00e9mo"
    assert main(["design", "--ke-min", "1e5", "--ke-max", "2e6", "--points", "3",
                 "--kf-only", "--out", str(out)]) == 0  # fmt: skip
    assert (out / "map_ke_kf.png").exists()
    assert f"wrote {tmp_path}/d\\xe9mo/map_ke_kf.png" in raw.getvalue().decode("ascii")
    assert sys.stdout.errors == "strict"  # restored


# -- F: nesting in TOML ------------------------------------------------------------------
def test_deeply_nested_toml_is_refused_naming_the_file(tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text('name = "deep"\nx = ' + "[" * 100_000 + "]" * 100_000 + "\n")
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    line = _one_line(capsys.readouterr().err)
    assert str(path) in line and "nests arrays or tables more than 32 levels" in line
    assert main(["run", "case2", "--set", "x=" + "[" * 5000 + "]" * 5000,
                 "--out", str(tmp_path / "o")]) == 2  # fmt: skip
    assert "a --set value nests" in _one_line(capsys.readouterr().err)
    from forceimpedance.studies.loader import parse

    assert parse("x = " + "[" * 30 + "]" * 30, "ok.toml")  # the limit leaves room


# -- H: SIGTERM cleans up like Ctrl-C ------------------------------------------------------
def test_sigterm_during_reproduce_removes_its_staging_folder(tmp_path):
    out = tmp_path / "paper"
    proc = subprocess.Popen([*FIC, "reproduce", "--case", "2", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    end = time.monotonic() + 120
    while not list(out.glob(".fic-partial-*")) and time.monotonic() < end:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    time.sleep(0.3)  # inside the run
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert _one_line(err) == "fic: interrupted (SIGTERM)"
    assert not out.exists() or list(out.iterdir()) == []


def test_the_signal_handlers_are_restored_after_main(capsys):
    before = signal.getsignal(signal.SIGTERM)
    assert main(["scenarios"]) == 0
    assert signal.getsignal(signal.SIGTERM) is before


# -- J: controllers pickle to working controllers ------------------------------------------
_INPUTS = [dict(x=0.0, v=0.0, fe=f, xd=1e-3, fd=100.0) for f in (0.0, 50.0, 150.0, 500.0, 20.0)]


def _controllers():
    from forceimpedance.controllers import build_controller, controller_names

    imp = fi.paper_impedance(1)
    return {name: build_controller(name, 2e-3, imp) for name in controller_names()}


def _run(ctrl):
    """The outputs of stepping ``ctrl`` through _INPUTS (copies: outputs are views)."""
    return [ctrl.step(**i).copy().acc_ref.tolist() + ctrl.output.x_ref.tolist()
            for i in _INPUTS]  # fmt: skip


def _unpickle_and_run(blob: bytes):
    return _run(pickle.loads(blob))


def test_every_controller_pickles_to_a_working_controller():
    ctrls = _controllers()
    for name, ctrl in ctrls.items():
        ctrl.step(**_INPUTS[2])  # a state and an output to carry
        twin = pickle.loads(pickle.dumps(ctrl))
        deep = copy.deepcopy(ctrl)
        assert not twin.params.flags.writeable
        want = _run(ctrl)
        assert _run(twin) == want == _run(deep), name
        assert len({tuple(o) for o in want}) > 1, name  # the outputs follow the force


def test_a_controller_sent_to_a_spawned_worker_works():
    ctrls = _controllers()
    blobs = {n: pickle.dumps(c) for n, c in ctrls.items()}
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        got = dict(zip(blobs, pool.map(_unpickle_and_run, blobs.values()), strict=True))
    for name, ctrl in ctrls.items():
        assert got[name] == _run(ctrl), name


# -- K: no option silently ignored ---------------------------------------------------------
@pytest.mark.parametrize("args, words", [
    (["design", "--model", "rcid", "--plant", "1dof"], ("--model rcid", "--plant 1dof")),
    (["design", "--model", "gaa", "--plant", "rcid"], ("--model gaa", "--plant rcid")),
    (["compare", "--out", "o", "--doc", ""], ("--doc",)),
    (["sweep", "s.toml", "--out", "o", "--scheduler", ""], ("--scheduler",)),
    (["sweep", "s.toml", "--out", "o", "--scheduler", "h:1", "--workers", "2"],
     ("--scheduler", "--workers")),
])  # fmt: skip
def test_contradictory_or_empty_options_are_refused(args, words, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    try:
        status = main(args)
    except SystemExit as exc:  # argparse's own refusal
        status = exc.code
    assert status == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("fic: error: ") and all(w in line for w in words), line
    assert not (tmp_path / "o").exists()


# -- L: library errors name the parameter and leave nothing --------------------------------
def _result():
    return fi.SimulationResult({"t": np.arange(3.0), "fe": np.zeros(3)}, {"t": "s", "fe": "N"})


def test_to_csv_refuses_a_folder_and_leaves_nothing(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    with pytest.raises(ParameterError, match=r"path must be a file, got .*run.* \(a folder\)"):
        _result().to_csv(folder)
    with pytest.raises(ParameterError, match=r"path must be a file you may write.*No such"):
        _result().to_csv(tmp_path / "missing" / "run.csv")
    with pytest.raises(ParameterError, match="every must be an integer >= 1"):
        _result().to_csv(tmp_path / "r.csv", every=0)
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["run"]
    _result().to_csv(tmp_path / "r.csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "run"]


@pytest.mark.parametrize("kw, message", [
    ({"fd": [100.0]}, r"fd must be a real number \[N\] or a Profile, got \[100.0\]"),
    ({"fd": np.array([100.0])}, r"fd must be a real number \[N\] or a Profile"),
    ({"surface": 2e6}, "surface must be an ElasticSurface, got float"),
    ({"rates": 1e-3}, "rates must be a Rates, got float"),
    ({"inner_loop": "ideal"}, "inner_loop must be an InnerLoop, got str"),
    ({"force_sensor": 500.0}, "force_sensor must be a ForceSensor"),
    ({"faults": fi.Fault("force_dropout", 0.1, 0.2)}, "faults must be a sequence of Fault"),
    ({"controller": None}, "controller must be a Controller"),
])  # fmt: skip
def test_simulate_1dof_names_the_bad_argument(kw, message):
    args = dict(controller=fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0),
                surface=fi.ElasticSurface(2e6), xd=1e-3, fd=100.0, duration=0.1,
                inner_loop=fi.InnerLoop("ideal"))  # fmt: skip
    with pytest.raises(ParameterError, match=message):
        fi.simulate_1dof(**{**args, **kw})


# -- M: a zero force limit ------------------------------------------------------------------
def test_a_zero_force_limit_gives_undefined_relative_metrics(tmp_path, capsys):
    args = ["run", "case2", "--set", "task.fd=[0.0]", "--set", "task.fd_times=[0.0]",
            "--set", "duration=1.0", "--set", "metrics.force_phase=[0.5, 1.0]",
            "--every", "50", "--out", str(tmp_path)]  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(args) == 0
    out = capsys.readouterr().out
    assert "force_rms_error_pct: undefined" in out
    assert not re.search(r": -0$", out, re.M), out  # a zero metric prints 0
    m = json.loads((tmp_path / "case2_metrics.json").read_text())
    assert m["force_rms_error_pct"] is None and m["mean_desired_force_N"] == 0.0
    from forceimpedance.studies.acceptance import ACCEPTANCE, failed

    rms = next(c for c in ACCEPTANCE["case2"] if c.metric == "force_rms_error_pct")
    assert rms.result(m) == "undefined" and not any("RMS" in f for f in failed("case2", m))


def test_metrics_never_hold_negative_zero_or_nan():
    from forceimpedance.studies.metrics import clean, format_metric, percent_of

    m = clean({"a": -0.0, "b": float("nan"), "c": 1.5, "d": "ok"})
    assert m == {"a": 0.0, "b": None, "c": 1.5, "d": "ok"} and str(m["a"]) == "0.0"
    assert percent_of(1.0, 0.0) is None and percent_of(1.0, 4.0) == 25.0
    assert [format_metric(x) for x in (None, -0.0, 2.0)] == ["undefined", "0", "2"]


# -- the minor points ---------------------------------------------------------------------
def test_the_demo_prints_the_largest_magnitude_of_x_minus_xd(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if "x - xd" in ln)
    import csv

    with open(tmp_path / "demo.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    err = max(abs(float(r["x [m]"]) - float(r["xd [m]"])) for r in rows)
    assert "|x - xd|" in line
    assert float(line.split(":")[1].split()[0]) == pytest.approx(err * 1e3, rel=0.2)


def test_kf_is_bounded_to_a_physical_range(capsys):
    with pytest.raises(ParameterError, match=r"KF must be at most 1e\+09 1/s.*got 1e\+300"):
        fi.ForceLoop(KF=1e300)
    assert fi.ForceLoop(KF=1e6).KF[0] == 1e6  # the runaway loops the tests provoke
    assert main(["demo", "--KF", "1e300", "--out", "unused"]) == 2
    assert "KF must be at most" in _one_line(capsys.readouterr().err)


def test_an_ft_bias_beyond_the_sensor_range_is_refused():
    from forceimpedance.plants.arm.params import ArmParams

    with pytest.raises(ParameterError, match=r"arm.ft_bias must be within the F/T sensor's "
                       r"range \(\|ft_bias\| < arm.ft_range = 200 N"):  # fmt: skip
        ArmParams(ft_bias=1e6)
    assert ArmParams(ft_bias=-5.0).ft_bias == -5.0


def test_kf_max_refuses_gain_sets_of_different_axes():
    from forceimpedance.analysis import kf_max

    with pytest.raises(ParameterError, match="free with 1 and contact with 3"):
        kf_max(fi.paper_impedance(1), fi.paper_impedance(3), 2e6)
    assert kf_max(fi.paper_impedance(3), fi.paper_impedance(3), 2e6, axis=2) == pytest.approx(
        65.4)


@pytest.mark.parametrize("option", ["--Kf", "--Kx", "--Kd"])
@pytest.mark.parametrize("value", ["5e-324", "1e-310", "1e-308"])
def test_a_vanishing_force_loop_stiffness_is_refused_not_a_crash(option, value, capsys):
    """A stiffness > 0 but subnormal or near it on the force-limited axis (the loop integrates
    fe / Kf and acts through Kx): was exit 70, LinAlgError from NaN in the sampled loop's
    matrix; now bad input naming the stiffness (and so is the controller itself)."""
    assert main(["stability", option, value]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "must be >= 1e-100" in err[0], err
    with pytest.raises(fi.ParameterError, match=r"Kf\[0\] must be >= 1e-100"):
        fi.ForceImpedanceController(0.002, fi.Impedance(200.0, 1.2e4, 1.8e5),
                                    contact=fi.Impedance(200.0, 1.2e4, float(value), "f"))


def test_a_small_but_representable_force_loop_stiffness_is_analysed(capsys):
    assert main(["stability", "--Kf", "1e-20", "--json"]) in (0, 3)
    assert "kf_max" in capsys.readouterr().out


def test_an_error_an_interrupt_caused_is_the_interrupt(monkeypatch, capsys):
    """An interrupt that lands inside a C extension's import reaches fic as that import's
    ImportError (numpy's "PyCapsule_Import could not import module", seen once in CI while
    the library loaded): it is reported as the interrupt, not as an internal error."""
    import forceimpedance.cli as cli
    from forceimpedance.cli import Interrupted

    def failing_import(signal_exc):
        def command(args):
            try:
                raise signal_exc
            except KeyboardInterrupt as exc:
                raise ImportError("PyCapsule_Import could not import module") from exc

        return command

    for exc, status, words in ((Interrupted(signal.SIGTERM), 143, "interrupted (SIGTERM)"),
                               (KeyboardInterrupt(), 130, "interrupted")):  # fmt: skip
        parser = cli.build_parser()
        real = parser.parse_args

        def parse(argv, real=real, exc=exc):
            ns = real(argv)
            ns.func = failing_import(exc)
            return ns

        monkeypatch.setattr(parser, "parse_args", parse)
        monkeypatch.setattr(cli, "build_parser", lambda parser=parser: parser)
        assert cli.main(["scenarios"]) == status
        line = _one_line(capsys.readouterr().err)
        assert line == f"fic: {words}"
