"""Acceptance thresholds of the paper's two simulation cases (section 4), stated once: the
reproduction (:mod:`forceimpedance.reports.reproduce`) reports them, the tests assert them."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Check:
    """One acceptance line: ``metrics[metric] <= limit`` (``<`` when ``strict``), the limit
    scaled by ``metrics[relative_to]`` when given.

    Parameters
    ----------
    label : str
        What the line says, as reported.
    metric : str
        Key of the metrics of :func:`forceimpedance.studies.metrics.scenario_metrics`.
    limit : float
        The bound [the metric's unit] (or a factor [-] of ``relative_to``).
    relative_to : str, optional
        Key of the metric the limit is a multiple of.
    strict : bool
        The bound itself fails.
    """

    label: str
    metric: str
    limit: float
    relative_to: str | None = None
    strict: bool = False

    def bound(self, metrics: dict) -> float:
        """The bound for these metrics (in the metric's unit).

        Parameters
        ----------
        metrics : dict
            A run's metrics.
        """
        scale = 1.0 if self.relative_to is None else float(metrics[self.relative_to])
        return self.limit * scale

    def undefined(self, metrics: dict) -> bool:
        """Whether this line cannot be judged: its metric (or what its bound is relative
        to) is undefined (None), e.g. a force error in % of a 0 N limit.

        Parameters
        ----------
        metrics : dict
            A run's metrics.
        """
        keys = (self.metric,) if self.relative_to is None else (self.metric, self.relative_to)
        return any(metrics.get(k) is None for k in keys)

    def result(self, metrics: dict) -> str:
        """``"pass"``, ``"FAIL"`` or ``"undefined"`` (:meth:`undefined`).

        Parameters
        ----------
        metrics : dict
            A run's metrics.
        """
        if self.undefined(metrics):
            return "undefined"
        return "pass" if self.passes(metrics) else "FAIL"

    def passes(self, metrics: dict) -> bool:
        """Whether ``metrics`` meet this line (False when it is :meth:`undefined`).

        Parameters
        ----------
        metrics : dict
            A run's metrics.
        """
        if self.undefined(metrics):
            return False
        value = float(metrics[self.metric])
        bound = self.bound(metrics)
        return value < bound if self.strict else value <= bound


ACCEPTANCE: dict[str, tuple[Check, ...]] = {
    "case1": (
        Check("hump force <= 1.15 fd", "hump_force_max_N", 1.15, "force_limit_N"),
        Check("flat force within 5 % of the impedance prediction", "flat_force_error_pct", 5.0),
        Check(
            "tracking error < 0.05 mm from 1 s after leaving contact",
            "free_space_error_after_mm",
            0.05,
            strict=True,
        ),  # fmt: skip
    ),
    "case2": (
        Check("force RMS error <= 5 % of the mean desired force", "force_rms_error_pct", 5.0),
        Check(
            "position never beyond xd by more than 0.1 mm in contact", "position_excess_max_mm", 0.1
        ),  # fmt: skip
    ),
}


def failed(case: str, metrics: dict, only: tuple[str, ...] | None = None) -> list[str]:
    """The labels of the acceptance lines of ``case`` that ``metrics`` fail, each with the
    value and the bound (empty: accepted; a line that is undefined for these metrics,
    :meth:`Check.undefined`, is not a failure).

    Parameters
    ----------
    case : str
        "case1" or "case2".
    metrics : dict
        The run's metrics.
    only : tuple of str, optional
        Check only the lines on these metrics.
    """
    out = []
    for c in ACCEPTANCE[case]:
        if only is not None and c.metric not in only:
            continue
        if not c.undefined(metrics) and not c.passes(metrics):
            out.append(f"{c.label}: {c.metric} = {metrics[c.metric]!r}, bound {c.bound(metrics)!r}")
    return out
