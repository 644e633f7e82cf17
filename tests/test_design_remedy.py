"""`fic stability`'s remedy and `fic design` answer the same question with the same numbers
(issue 25, item 4): the proposed contact dynamics and KF of an unstable loop's remedy are
what the `fic design` command it names prints, and the rates' period aliases are the rates."""

import re

import pytest

from forceimpedance.cli import main

NUM = r"([-+0-9.e]+)"
REMEDY = re.compile(rf"or contact dynamics Mf = {NUM} kg, Bf = {NUM} N s/m, Kf = {NUM} N/m "
                    rf"with KF = {NUM} 1/s \(fic design --ke-min {NUM} --ke-max {NUM}, the "
                    "same gains and rates\\)")  # fmt: skip
PROPOSAL = re.compile(rf"proposed contact dynamics: Mf = {NUM} kg, Bf = {NUM} N s/m, "
                      rf"Kf = {NUM} N/m \(.*\), KF = {NUM} 1/s")  # fmt: skip

CASES = [
    ["--KF", "50", "--Ke", "5e6"],
    ["--KF", "80"],
    ["--inner-loop", "second_order"],
    ["--delay", "--KF", "45"],
    ["--Ke", "2e7", "--KF", "40"],
    ["--Bf", "8e3", "--KF", "30", "--Ke", "3e6", "--controller-rate", "250"],
]


def _run(capsys, argv) -> tuple[int, str]:
    status = main(argv)
    return status, capsys.readouterr().out


def _without(argv, names):
    """``argv`` less the options ``names`` and their values."""
    out, skip = [], False
    for word in argv:
        if skip:
            skip = False
            continue
        if word in names:
            skip = True
            continue
        out.append(word)
    return out


@pytest.mark.parametrize("argv", CASES, ids=[" ".join(c) for c in CASES])
def test_the_stability_remedy_is_what_fic_design_prints(capsys, argv):
    status, text = _run(capsys, ["stability", *argv])
    assert status == 3, text
    m = REMEDY.search(text)
    assert m, text
    mf, bf, kf, gain, ke_min, ke_max = m.groups()
    assert ke_min == ke_max
    # the same gains, inner loop and rates; the stiffness as a range of one point
    design_argv = ["design", *_without(argv, ("--KF", "--Ke")), "--ke-min", ke_min,
                   "--ke-max", ke_max]  # fmt: skip
    _, out = _run(capsys, design_argv)
    p = PROPOSAL.search(out)
    assert p, out
    assert p.groups()[:3] == (mf, bf, kf)  # both at 4 significant digits
    assert f"{float(p.group(4)):.3g}" == gain  # the remedy prints KF to 3
    # the proposal given to fic design as the contact dynamics is proposed again, same KF
    given = ["--Mf", mf, "--Bf", bf, "--Kf", kf]
    _, again = _run(capsys, [*design_argv, *given])
    q = PROPOSAL.search(again)
    assert q and q.groups()[:3] == (mf, bf, kf), again
    assert abs(float(q.group(4)) - float(p.group(4))) <= 1e-3 * float(p.group(4))


def test_the_period_aliases_are_the_rates(capsys):
    for command in (["stability", "--KF", "50", "--Ke", "5e6"],
                    ["design", "--ke-min", "1e5", "--ke-max", "1e6", "--kf-only"]):  # fmt: skip
        rate = _run(capsys, [*command, "--controller-rate", "1000", "--inner-rate", "2000"])
        period = _run(capsys, [*command, "--controller-dt", "1e-3", "--inner-dt", "5e-4"])
        assert rate == period
    status = main(["stability", "--controller-rate", "1000", "--controller-dt", "1e-3"])
    assert status == 2
    assert "give --controller-rate or --controller-dt, not both" in capsys.readouterr().err
