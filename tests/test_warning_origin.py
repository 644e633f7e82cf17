"""The library's warnings point at the user's line (here: this file), not at the package's
internals (a ``strict_kwargs`` wrapper in ``_validate.py``, ``tasks.py`` ...)."""

import inspect
import warnings

import forceimpedance as fi
from forceimpedance.analysis import check_controller_stability, checked_controller
from forceimpedance.sim import Rates
from forceimpedance.sim.contact_status import warn_if_unstable
from forceimpedance.studies.scenario import load
from forceimpedance.studies.stability_check import check_rcid
from forceimpedance.studies.tasks import approach_contact_retract

# KF = 200 1/s on the paper's axis at Ke = 2e6 N/m: beyond the sampled bound (52 1/s at
# 500 Hz / 1 kHz), so the check warns and the contact oscillates in the run
KF_UNSTABLE = 200.0
RATES = Rates(1e-3, 1e-3, 2e-3)
IMP = fi.paper_impedance(1)


def next_line() -> int:
    """The line after the caller's (where the call under test stands, on one line)."""
    return inspect.currentframe().f_back.f_lineno + 1


def points_here(caught, category, line):
    hits = [w for w in caught if issubclass(w.category, category)]
    assert hits, [str(w.message) for w in caught]
    for w in hits:
        assert (w.filename, w.lineno) == (__file__, line), (w.filename, w.lineno)


def test_stability_check_points_at_the_caller():
    ctrl = fi.ForceImpedanceController(2e-3, IMP, KF=KF_UNSTABLE)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = next_line()
        check_controller_stability(ctrl, 2e6)
    points_here(caught, fi.StabilityWarning, line)


def test_an_explicit_stacklevel_keeps_its_meaning():
    ctrl = fi.ForceImpedanceController(2e-3, IMP, KF=KF_UNSTABLE)

    def helper():  # stacklevel 2: the line calling the function that called the check
        check_controller_stability(ctrl, 2e6, stacklevel=2)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = next_line()
        helper()
    points_here(caught, fi.StabilityWarning, line)


def test_checked_controller_points_at_the_caller():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = next_line()
        checked_controller(fi.ForceImpedanceController, 2e6, 2e-3, IMP, KF=KF_UNSTABLE)
    points_here(caught, fi.StabilityWarning, line)


def test_a_task_points_both_warnings_at_the_caller():
    # the pre-run check (through tasks.py) and the run's contact status (through
    # simulate_1dof and its strict_kwargs wrapper: was _validate.py)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = next_line()
        approach_contact_retract(KF=KF_UNSTABLE, rates=RATES)
    points_here(caught, fi.StabilityWarning, line)
    points_here(caught, fi.UnstableContactWarning, line)


def test_simulate_1dof_points_at_the_caller():
    ctrl = fi.ForceImpedanceController(2e-3, IMP, KF=KF_UNSTABLE)
    xd = fi.Waypoints((0.0, 0.5), (-1e-3, 1e-3))
    surface = fi.ElasticSurface(2e6, 0.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = next_line()
        fi.simulate_1dof(ctrl, surface, xd, fd=100.0, duration=3.0, rates=RATES)
    points_here(caught, fi.UnstableContactWarning, line)


def test_the_rcid_check_points_at_the_caller():
    run = load("case1").with_overrides(["gains.KF=1000"]).build()  # beyond its 194 1/s
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = next_line()
        check_rcid(run)
    points_here(caught, fi.StabilityWarning, line)


def test_warn_if_unstable_defaults_to_the_first_line_outside_the_package():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = approach_contact_retract(KF=KF_UNSTABLE, rates=RATES)
    assert not res.contact_status.ok  # a status to warn about
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = next_line()
        warn_if_unstable(res.contact_status)
    points_here(caught, fi.UnstableContactWarning, line)
