"""``fic design``'s free-space sizing (issue 25, item 3): :func:`design_free_space` follows
docs/sizing.md's recipe, its window is :func:`stable_dynamics_window`'s, the contact dynamics
and KF designed on it are stable at every stiffness of the range at the real rates (checked
on a grid it was not designed on, and on rates and ranges the rule was not tuned on), and the
command prints and returns it."""

import json
import math
import re

import numpy as np
import pytest

import forceimpedance as fi
import forceimpedance.analysis.design as design
from forceimpedance.analysis.design import design_contact, design_free_space
from forceimpedance.analysis.discrete import has_stable_gain
from forceimpedance.analysis.loop_model import LoopModel, sampled_kf_max_grid
from forceimpedance.cli import main

# (range [N/m], loop): the task (250 Hz / 1 kHz, second order 400 rad/s), the
# command line's default rates on 1e4..1e7 N/m, and one the rule's fractions were not read
# off (1 kHz / 2 kHz, first order 600 rad/s)
CASES = {
    "task": ((5e3, 5e6), LoopModel(4e-3, 1e-3, fi.InnerLoop("second_order", 400.0))),
    "default": ((1e4, 1e7), LoopModel(2e-3, 1e-3)),
    "other": ((2e4, 2e6), LoopModel(1e-3, 5e-4, fi.InnerLoop("first_order", 600.0))),
}


@pytest.fixture(scope="module")
def designs():
    out = {}
    for name, ((lo, hi), loop) in CASES.items():
        fs = design_free_space(lo, hi, loop)
        on = design_contact(fs.free, fs.free, lo, hi, loop, suggest=False)
        out[name] = (fs, on)
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_the_design_on_the_sized_dynamics_is_stable_over_the_range(designs, name):
    """At the real rates the designed KF is stable at every stiffness of a grid of 41 points
    offset from the design's (8 per decade): the sampled bound is above KF everywhere.
    Measured: the smallest bound over KF on this grid is 2.006, 2.001 and 2.004 (the gain
    margin 2 holds between the design's points too); 1.5 is asked."""
    (lo, hi), loop = CASES[name]
    fs, on = designs[name]
    assert fs.feasible and on.feasible
    grid = np.geomspace(lo * 1.013, hi * 1.25 / 1.013, 41)
    bounds = sampled_kf_max_grid(fs.free, on.contact, grid, loop)
    assert np.all(bounds >= 1.5 * on.design.KF), bounds.min() / on.design.KF


@pytest.mark.parametrize("name", list(CASES))
def test_the_sizing_is_the_documented_rule(designs, name):
    """w = 0.1 x the loop's limit (inner loop and pi/Tc in series), two digits; critical
    damping; Md puts the contact mode at 0.25 x the limit on ke_max x 1.25 (Md rounded up,
    so the mode is at most that); the window holds w with room 1.5 on both sides."""
    (lo, hi), loop = CASES[name]
    fs, _ = designs[name]
    nyq = math.pi / loop.controller_dt
    il = loop.inner_loop
    limit = nyq if il.kind == "ideal" else 1.0 / (1.0 / il.bandwidth + 1.0 / nyq)
    assert fs.w_limit == pytest.approx(limit, rel=1e-12)
    assert fs.wn == float(f"{0.1 * limit:.2g}") and fs.moved == "" and len(fs.tried) == 1
    md, bd, kd = (float(x[0]) for x in (fs.free.M, fs.free.B, fs.free.K))
    assert kd == pytest.approx(md * fs.wn**2, rel=1e-12)
    assert bd == pytest.approx(2.0 * md * fs.wn, rel=1e-12)
    mode = math.sqrt((kd + 1.25 * hi) / md)
    assert fs.contact_mode == pytest.approx(mode, rel=1e-12)
    assert 0.23 * limit <= mode <= 0.25 * limit
    assert fs.window[0] * 1.5 <= fs.wn <= fs.window[1] / 1.5


def test_the_window_is_stable_dynamics_windows(designs):
    """The bisected window around w is stable_dynamics_window's (61 frequencies from 1 to
    3000 rad/s, 9 stiffnesses) to its grid step: of that grid, the frequencies just inside
    the edges have a stable KF at all 9 stiffnesses and those beyond the edges' brackets
    have not (has_stable_gain, one loop at a time)."""
    (lo, hi), loop = CASES["task"]
    fs, _ = designs["task"]
    ws = np.geomspace(1.0, 3000.0, 61)
    kes = np.geomspace(lo, 1.25 * hi, 9)

    def stable(w):
        imp = fi.Impedance(fs.mass, 2.0 * fs.mass * w, fs.mass * w * w)
        return all(has_stable_gain(imp, imp, k, loop.controller_dt, loop.inner_dt,
                                   loop.inner_loop) for k in kes)  # fmt: skip

    step = ws[1] / ws[0]  # the bisection's resolution too: each edge is bracketed in
    # [edge / step, edge] (slow) and [edge, edge x step] (fast)
    first = ws[ws >= fs.window[0]][0]  # the grid's slowest point inside the window
    last = ws[ws <= fs.window[1]][-1]
    assert stable(first) and stable(last)
    assert not stable(ws[ws < fs.window[0] / step][-1])
    assert not stable(ws[ws > fs.window[1] * step][0])


def test_md_is_doubled_and_w_slowed_when_the_rule_falls_short(monkeypatch):
    """With a contact mode asked at 0.9 x the limit the rule's Md is too light: it is
    doubled until w / 1.5 is stable. With w asked at 0.3 x the limit (80 rad/s) and the
    contact mode at 0.4 x, the window's top (100 rad/s) over 1.5 is below w: w is slowed to
    it; at 0.5 x the window (47 to 78 rad/s) is too narrow for 1.5 on both sides: its
    geometric middle. Every proposal is still stable over the range."""
    (lo, hi), loop = CASES["task"]
    coarse = np.geomspace(lo, 1.25 * hi, 9)
    monkeypatch.setattr(design, "CONTACT_FRACTION", 0.9)
    heavy = design_free_space(lo, hi, loop)
    assert len(heavy.tried) > 1 and heavy.feasible
    assert all(b == 2.0 * a for a, b in zip(heavy.tried[:-1], heavy.tried[1:], strict=True))
    before = design._all_stable(heavy.tried[-2], 1.0, [(heavy.wn / 1.5, coarse)], loop)
    assert not before[0]  # the inertia before the last had no room at the slow end
    monkeypatch.setattr(design, "FREE_FRACTION", 0.3)
    monkeypatch.setattr(design, "CONTACT_FRACTION", 0.4)
    slower = design_free_space(lo, hi, loop)
    assert slower.moved == "slower" and slower.wn < slower.w_target
    assert slower.window[1] / 1.5 / 1.1 <= slower.wn <= slower.window[1] / 1.5
    monkeypatch.setattr(design, "CONTACT_FRACTION", 0.5)
    middle = design_free_space(lo, hi, loop)
    assert middle.moved == "middle"
    assert middle.wn == pytest.approx(math.sqrt(middle.window[0] * middle.window[1]), rel=0.05)
    grid = np.geomspace(lo, 1.25 * hi, 26)  # design_contact's grid: a stable KF at every Ke
    for fs in (heavy, slower, middle):
        assert design._all_stable(fs.mass, 1.0, [(fs.wn, grid)], loop)[0], fs


def test_bad_input_names_the_parameter():
    with pytest.raises(fi.ParameterError, match=r"zeta must be in \[0.1, 10.0\], got 0.01"):
        design_free_space(1e4, 1e7, zeta=0.01)
    with pytest.raises(fi.ParameterError, match="Ke_max"):
        design_free_space(1e7, 1e4)


TASK = ["design", "--ke-min", "5e3", "--ke-max", "5e6", "--controller-rate", "250",
        "--inner-rate", "1000", "--inner-loop", "second_order",
        "--inner-bandwidth", "400"]  # fmt: skip


def _run(argv) -> tuple[int, str]:
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(argv)
    return status, buf.getvalue()


@pytest.fixture(scope="module")
def task_run():
    """``fic design`` on the task without free-space dynamics (text), then with the whole
    design it printed given back (JSON)."""
    status, text = _run(TASK)
    line = re.search(r"the whole design, as options .*?: (--Md .*)", text).group(1).split()
    given = line[: line.index("--KF")]
    again = _run([*TASK, *given, "--json"])
    return status, text, float(line[line.index("--KF") + 1]), again


def test_the_command_sizes_and_designs_on_it(task_run, designs):
    status, text, gain, _ = task_run
    assert status == 0
    fs, on = designs["task"]
    md, bd, kd = (float(x[0]) for x in (fs.free.M, fs.free.B, fs.free.K))
    assert (f"free-space dynamics sized for this range, rates and inner loop: Md = {md:.4g} kg, "
            f"Bd = {bd:.4g} N s/m, Kd = {kd:.4g} N/m (natural frequency {fs.wn:.3g} rad/s"
            ) in text  # fmt: skip
    assert f"for w from {fs.window[0]:.3g} to {fs.window[1]:.3g} rad/s" in text
    assert "0.1 x the loop's limit 265 rad/s (the inner loop's 400 rad/s and pi/Tc" in text
    assert f"KF = {on.design.KF:.4g} 1/s" in text.split("designed on them")[1]
    assert gain == float(f"{on.design.KF:.6g}")
    # today's lines come first, unchanged: the given dynamics' design and proposal
    assert text.index("proposed contact dynamics:") < text.index("free-space dynamics sized")


def test_the_whole_design_given_back_is_proposed_again(task_run, designs):
    """The printed whole design (6 digits), given as the dynamics, has the same contact
    proposal and KF (within 1e-5: the 6 digits; measured 1.3e-7), and the sizing is then
    the same but for information only (--json: free_space, not designed on)."""
    _, _, gain, (status, js) = task_run
    assert status == 0
    out = json.loads(js)
    fs, on = designs["task"]
    assert out["proposal"]["KF"] == pytest.approx(gain, rel=1e-5)
    assert out["proposal"]["contact"]["Mf"] == float(on.contact.M[0])
    f = out["free_space"]
    assert f["given"] is True and f["designed_on"] is False and f["proposal"] is None
    assert (f["Md"], f["Bd"], f["Kd"], f["wn_rad_s"]) == (
        float(fs.free.M[0]), float(fs.free.B[0]), float(fs.free.K[0]), fs.wn)  # fmt: skip
    assert f["window_rad_s"] == list(fs.window) and f["tried_Md"] == list(fs.tried)


def test_json_and_text_of_a_small_grid(capsys):
    """Without dynamics, --json carries the design on the sizing (the same as its
    text); with --Md the sizing is for information."""
    small = ["design", "--ke-min", "1e5", "--ke-max", "1e6", "--points", "3"]
    assert main([*small, "--json"]) == 0
    f = json.loads(capsys.readouterr().out)["free_space"]
    assert f["given"] is False and f["designed_on"] is True
    assert f["proposal"]["feasible"] and f["proposal"]["contact"]["Kf"] == f["Kd"]
    assert main([*small, "--Md", "300"]) == 0
    text = capsys.readouterr().out
    assert "for information (--Md/--Bd/--Kd given: the design above is on yours)" in text
    assert "designed on them" not in text and "the whole design" not in text


def test_kf_only_has_no_sizing(capsys):
    args = ["design", "--ke-min", "1e5", "--ke-max", "1e6", "--points", "3", "--kf-only"]
    assert main([*args, "--json"]) == 0
    assert "free_space" not in json.loads(capsys.readouterr().out)
    assert main(args) == 0
    assert "free-space dynamics" not in capsys.readouterr().out
