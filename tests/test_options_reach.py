"""No option of the command line is silently ignored (issue 25): every numeric option of
``fic demo``, ``fic run``, ``fic stability`` and ``fic design``, changed alone from a base
command to another valid value, changes what the command writes (its standard output,
or the run's CSV), or is refused with a one-line error (exit status 2).

What the demo "writes" includes the run it simulates (the controller's parameter table,
the rates, the surface, the inner loop): an option that reaches the run but has no effect
on this task (``--alpha``, the pull limit, on a surface that never pulls) is not ignored.
The exit status counts as output (``--max-force`` under the demo's peak: status 4).

The options are read from the parser, so a new numeric option fails here until it has a
value below (``CHANGED``): a test of every option, not of a list kept by hand.
"""

from __future__ import annotations

import hashlib
import json

import pytest

from forceimpedance.cli import build_parser, main

#: The value each numeric option is changed to, per command (valid, and different from
#: the base command's). A ``None`` marks an option that takes a file or folder.
CHANGED = {
    "demo": {
        "Md": "250", "Bd": "1.5e4", "Kd": "2e5", "Mx": "250", "Mf": "300", "Bx": "1.5e4",
        "Bf": "2e4", "Kx": "2.5e5", "Kf": "2.5e5", "KF": "30", "Ke": "1e6", "fd": "80",
        "alpha": "0.5", "plant_dt": "2e-4", "inner_dt": "5e-4", "controller_dt": "4e-3",
        "inner_bandwidth": "300", "inner_damping": "0.5", "max_force": "105",
    },
    "design": {
        "Md": "250", "Bd": "1.5e4", "Kd": "2e5", "Mx": "250", "Mf": "300", "Bx": "1.5e4",
        "Bf": "2e4", "Kx": "2.5e5", "Kf": "2.5e5", "inner_bandwidth": "300",
        "inner_damping": "0.5", "controller_rate": "250", "inner_rate": "2000",
        "controller_dt": "4e-3", "inner_dt": "5e-4", "ke_min": "1e5", "ke_max": "1e6",
        "ke_margin": "1.5", "gain_margin": "3", "points": "7", "max_force": "150",
        "fd": "90",
    },
    "run": {"every": "3", "max_force": "110"},
    "stability": {
        "Md": "250", "Bd": "1.5e4", "Kd": "2e5", "Mx": "250", "Mf": "300", "Bx": "1.5e4",
        "Bf": "2e4", "Kx": "2.5e5", "Kf": "2.5e5", "KF": "30", "Ke": "1e6",
        "inner_bandwidth": "300", "inner_damping": "0.5", "controller_rate": "250",
        "inner_rate": "2000", "controller_dt": "4e-3", "inner_dt": "5e-4", "ke_min": "1e5",
        "ke_max": "1e7", "force": "50", "dx": "1e-3",
    },
}

#: The base command, whose own values the changes above differ from (``fic design`` on a
#: 5-point grid: a fifth of a second), and the file of its folder that is compared.
BASE = {"demo": ["demo"], "stability": ["stability"], "design": ["design", "--points", "5"],
        "run": ["run", "demo1dof"]}  # fmt: skip
FILES = {"demo": "demo.csv", "run": "demo1dof.csv"}
#: Lines of the standard output that change from run to run (timings).
_TIMING = ("wall_time_s:", "compile_time_s:")


def _numeric_options(command: str) -> dict[str, str]:
    """dest -> option string of every option of ``command`` that takes one number."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.choices and command in a.choices)
    found = {}
    for action in sub.choices[command]._actions:
        name = getattr(action.type, "__name__", "")
        if action.option_strings and action.nargs is None and (
                action.type in (int, float) or name.startswith("positive")):  # fmt: skip
            found[action.dest] = action.option_strings[0]
    return found


RUNS: list = []  # the runs the demo and fic run simulated, in order


def _patch(mp) -> None:
    """A 1-dof run's figure is drawn from the run its CSV holds: not drawn here (half a
    second a run), the CSV compared instead; and the run simulated is kept (:data:`RUNS`)."""
    import forceimpedance.plotting.onedof as plots
    import forceimpedance.reports.reproduce as reproduce
    import forceimpedance.studies.scenario as scenario

    simulate = scenario.simulate

    def keep(run, *args, **kwargs):
        RUNS.append(run)
        return simulate(run, *args, **kwargs)

    mp.setattr(plots, "plot_1dof", lambda *a, **k: None)
    mp.setattr(scenario, "simulate", keep)
    mp.setattr(reproduce, "simulate", keep)  # fic run's (imported by name there)


def _run_digest(h) -> None:
    if RUNS:
        run = RUNS.pop()
        h.update(run.controller.params.tobytes())
        h.update(repr((run.rates, run.surface, run.inner_loop)).encode())
    RUNS.clear()


@pytest.fixture(autouse=True)
def _patched(monkeypatch):
    _patch(monkeypatch)


def _written(command: str, status: int, stdout: str, out) -> str:
    """A digest of what the command wrote: exit status, standard output (its folder's
    name and timing lines left out), the compared file and the run simulated."""
    lines = [ln for ln in stdout.replace(str(out), "OUT").splitlines()
             if not ln.startswith(_TIMING)]  # fmt: skip
    h = hashlib.sha256("\n".join([str(status), *lines]).encode())
    if command in FILES and (out / FILES[command]).exists():
        h.update((out / FILES[command]).read_bytes())
    _run_digest(h)
    return h.hexdigest()


def _digest(command: str, args: list[str], tmp_path, capsys) -> tuple[int, str, str]:
    """(exit status, a digest of what the command wrote, its standard error)."""
    out = tmp_path / "out"
    extra = ["--out", str(out)] if command in FILES else []
    status = main([*args, *extra])
    captured = capsys.readouterr()
    return status, _written(command, status, captured.out, out), captured.err


@pytest.mark.parametrize("command", sorted(CHANGED))
def test_every_numeric_option_has_a_changed_value(command):
    assert sorted(_numeric_options(command)) == sorted(CHANGED[command])


@pytest.fixture(scope="module")
def base_digest(tmp_path_factory):
    import contextlib
    import io

    mp = pytest.MonkeyPatch()
    _patch(mp)
    digests = {}
    for command, args in BASE.items():
        out = tmp_path_factory.mktemp(command) / "out"
        buf = io.StringIO()
        extra = ["--out", str(out)] if command in FILES else []
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
            status = main([*args, *extra])
        digests[command] = (status, _written(command, status, buf.getvalue(), out))
    mp.undo()
    return digests


#: Changes whose command is a study (fic design --max-force: a search by simulation, 12 s;
#: tests/test_peak_force.py runs it in the default run): slow.
SLOW = {("design", "max_force")}


@pytest.mark.parametrize("command, dest", [
    pytest.param(c, d, marks=[pytest.mark.slow] if (c, d) in SLOW else [])
    for c in sorted(CHANGED) for d in CHANGED[c]])  # fmt: skip
def test_a_changed_option_changes_the_output_or_is_refused(command, dest, base_digest,
                                                           tmp_path, capsys):  # fmt: skip
    option = _numeric_options(command)[dest]
    status, digest, err = _digest(command, [*BASE[command], option, CHANGED[command][dest]],
                                  tmp_path, capsys)  # fmt: skip
    if status == 2:  # refused: one line that names the option
        lines = err.strip().splitlines()
        assert len(lines) == 1 and option in lines[0], err
        return
    assert digest != base_digest[command][1], f"{option} {CHANGED[command][dest]} changed nothing"


@pytest.mark.parametrize("command, same", [("demo", ["--Md", "200"]),
                                           ("stability", ["--Md", "200"]),
                                           ("design", ["--gain-margin", "2"]),
                                           ("run", ["--every", "1"])])
def test_an_option_at_its_base_value_changes_nothing(command, same, base_digest, tmp_path,
                                                     capsys):  # fmt: skip
    # the comparison can fail: the base command's own value, given, writes the same
    status, digest, _ = _digest(command, [*BASE[command], *same], tmp_path, capsys)
    assert (status, digest) == base_digest[command]


def test_the_json_of_stability_names_what_changed(capsys):
    # a spot check that the digest compares numbers, not only text: the sampled bound moves
    assert main(["stability", "--json"]) == 0
    base = json.loads(capsys.readouterr().out)["kf_max"]
    assert main(["stability", "--json", "--Bd", "1.5e4"]) == 0
    assert json.loads(capsys.readouterr().out)["kf_max"] != base


@pytest.mark.parametrize("args, option", [
    (["stability", "--inner-bandwidth", "400"], "--inner-bandwidth"),  # the default's value
    (["design", "--kf-only", "--inner-damping", "0.7071", "--inner-loop", "first_order"],
     "--inner-damping"),
    (["design", "--controller", "force_impedance_adaptive", "--max-force", "0"],
     "--max-force"),  # 0 is given too (it once passed as "not given")
])  # fmt: skip
def test_an_option_given_where_it_does_not_apply_is_refused_whatever_its_value(args, option,
                                                                              capsys):  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0], err


def test_points_refines_the_proposal_s_grid_and_never_coarsens_it(capsys):
    # 2 stiffnesses once gave a proposal whose claimed margin did not hold between them
    assert main(["design", "--points", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["range"]) == 2  # the KF design's own grid is the one asked for
    assert len(out["proposal"]["design"]["range"]) >= 13
