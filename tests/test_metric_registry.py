"""The metrics registry: every metric a run reports is registered once (name, unit,
definition, which way is better), and the comparison, sweeps and the docs read it."""

import numpy as np
import pytest

from forceimpedance.errors import ParameterError
from forceimpedance.studies import compare, metric_registry
from forceimpedance.studies.metric_registry import Metric
from forceimpedance.studies.metrics import contact_metrics, scenario_metrics, status_metrics


def _kind_ok(metrics: dict, kind: str, optional: set) -> None:
    for name in metrics:
        m = metric_registry.get(name)  # an unregistered key is an error
        assert kind in m.kinds, (name, m.kinds)
    given = {m.name for m in metric_registry.metrics(kind)}
    assert given - set(metrics) <= optional, given - set(metrics)


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_every_scenario_metric_is_registered_with_its_kind(rcid_run, case):
    """The paper's cases (the session's shared runs): every key of their metrics is a
    registered metric of their kind, and every metric of the kind is there (the free-space
    error only when the run lasts that long after the last contact)."""
    res, run, metrics = rcid_run(case)
    _kind_ok(metrics, case, {"free_space_error_after_mm"})
    _kind_ok(status_metrics(res), "status", set())
    generic = scenario_metrics(res, run, {})
    _kind_ok(generic, "generic", set())


def test_a_metric_names_its_unit_and_direction():
    with pytest.raises(ParameterError, match=r"must end with its unit's suffix '_N'"):
        Metric("peak_mm", "N", "", "a peak")
    with pytest.raises(ParameterError, match="better must be one of lower, higher, fd, zero"):
        Metric("peak_N", "N", "", "a peak", "smaller")
    with pytest.raises(ParameterError, match="kinds must be some of contact"):
        Metric("peak_N", "N", "", "a peak", kinds=("sweep",))
    with pytest.raises(ParameterError, match="is registered already"):
        metric_registry.register(Metric("impact_peak_N", "N", "x", "x", compute=lambda r: 0.0))
    with pytest.raises(ParameterError, match="a contact metric needs its compute"):
        metric_registry.register(Metric("peak_N", "N", "", "a peak"))
    with pytest.raises(ParameterError, match="unknown metric 'nope'; registered: impact_peak_N"):
        metric_registry.get("nope")


def test_a_new_contact_metric_is_one_registration(tmp_path):
    """Registered with its computation, a metric is computed by contact_metrics and shown
    by the comparison's CSV, its Markdown table and legend, and the metrics page."""
    t = np.arange(0.0, 2.0, 1e-3)
    fe = np.where(t > 0.5, 50.0, 0.0)
    fd = np.full_like(t, 50.0)
    new = Metric("time_in_contact_s", "s", "in contact", "time with fe > 0.5 N",
                 compute=lambda r: float(np.count_nonzero(r.contact) * r.dt))  # fmt: skip
    metric_registry.register(new)
    try:
        m = contact_metrics(t, fe, fd, t * 0.0, t * 0.0, [1.5, 1.9])
        assert m["time_in_contact_s"] == pytest.approx(1.499, abs=1.5e-3)  # 0.501 .. 1.999 s
        row = {"case": "c", "plant": "1dof", "controller": "x", "status": "ok", **m}
        compare.write_csv([row], tmp_path / "c.csv")
        header, line = (tmp_path / "c.csv").read_text().splitlines()
        assert header.split(",")[-1] == "time_in_contact_s" and line.endswith(",1.499")
        case = compare.Case("c", "1dof", {})
        md = compare.markdown([row], [case], "fic compare")
        assert "in contact [s]" in md and "in contact = time with fe > 0.5 N" in md
        assert "| `time_in_contact_s` | s | lower | time with fe > 0.5 N |" in (
            metric_registry.markdown())
    finally:
        metric_registry._REGISTRY.pop("time_in_contact_s")


def test_the_metrics_page_lists_every_metric_under_each_of_its_kinds():
    page = metric_registry.markdown()
    for m in metric_registry.metrics():
        for kind in m.kinds:
            section = page.split(f"\n## {kind}\n", 1)[1].split("\n## ", 1)[0]
            assert f"| `{m.name}` | {m.unit or '-'} |" in section, (kind, m.name)
    assert page.count("| `impact_force_peak_N` |") == 3  # case1, case2, generic


def test_sweep_figures_read_the_direction_and_units():
    """The worst value a sweep figure draws is the registry's: the smallest of a metric
    where higher is better (force_min_N), the largest where lower is; its axis the
    registry's unit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from forceimpedance.plotting.sweep import metric_figure

    rows = [{"surface.stiffness": 1e5, "force_min_N": v, "force_max_N": v} for v in (3.0, 7.0)]
    low = metric_figure(rows, "surface.stiffness", "force_min_N").axes[0]
    high = metric_figure(rows, "surface.stiffness", "force_max_N").axes[0]
    assert list(low.lines[0].get_ydata()) == [3.0] and "worst (smallest)" in low.get_title()
    assert list(high.lines[0].get_ydata()) == [7.0] and "worst (largest)" in high.get_title()
    assert low.get_ylabel() == "force_min_N [N]"
    plt.close("all")


def test_cap_violation_grace_windows_read_the_limit_at_each_sample(tmp_path):
    """The time over the cap from 0.1, 0.2 and 0.4 s after the first contact, against the
    samples counted by hand, with a limit that falls from 80 to 20 N at 1 s: the cap is
    1.05 fd + 1 N at each sample (85 N, then 22 N), so 50 N is over it only after the fall.
    Over (1 ms samples): 0.50-0.55 s, 0.65-0.68 s and 0.75-0.80 s at 90 N, 1.0-1.3 s at
    50 N; the grace windows end at 0.6, 0.7 and 0.9 s, inside stretches under the cap."""
    n, dt = 2000, 1e-3
    t = np.arange(n) * dt
    i = np.arange(n)
    fd = np.where(i < 1000, 80.0, 20.0)
    fe = np.where(i < 500, 0.0, 50.0)
    for a, b in ((500, 550), (650, 680), (750, 800)):
        fe[a:b] = 90.0
    fe[1300:] = 20.0
    m = contact_metrics(t, fe, fd, t * 0.0, t * 0.0, [1.5, 1.9])
    assert m["cap_violation_s"] == pytest.approx((50 + 30 + 50 + 300) * dt, abs=1e-12)
    assert m["cap_violation_after_0p1_s"] == pytest.approx((30 + 50 + 300) * dt, abs=1e-12)
    assert m["cap_violation_after_s"] == pytest.approx((50 + 300) * dt, abs=1e-12)
    assert m["cap_violation_after_0p4_s"] == pytest.approx(300 * dt, abs=1e-12)
    assert m["steady_force_error_N"] == 0.0  # 20 N against the limit of then, 20 N
    # in the CSV, not in the Markdown tables (no label), on the metrics page with units
    row = {"case": "c", "plant": "1dof", "controller": "x", "status": "ok", **m}
    compare.write_csv([row], tmp_path / "c.csv")
    header = (tmp_path / "c.csv").read_text().splitlines()[0].split(",")
    assert header.index("cap_violation_after_s") + 1 == header.index("cap_violation_after_0p1_s")
    assert "cap_violation_after_0p4_s" in header
    md = compare.markdown([row], [compare.Case("c", "1dof", {})], "fic compare")
    assert "0.4 s after first contact" not in md and "| viol. >0.2 s [s] |" in md
    page = metric_registry.markdown()
    assert ("| `cap_violation_after_0p4_s` | s | lower | time with fe > 1.05 fd + 1 N from 0.4 s "
            "after first contact on |") in page  # fmt: skip
