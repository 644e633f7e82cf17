"""The metrics registry: every metric a run reports, once, by name.

A :class:`Metric` holds a metric's name (its unit's suffix included: ``impact_peak_N``),
unit, table heading, definition, which way is better and the reports that give it
(:data:`KINDS`). The comparison's CSV and Markdown tables, the sweeps' tables and figures
and the documentation's metrics page (``docs/metrics.md``, :func:`markdown`) read it. The
comparison's contact metrics carry their computation too (``compute``, on a
:class:`~forceimpedance.studies.metrics.ContactRun`): a new one is one :func:`register`
call (:func:`forceimpedance.studies.metrics.contact_metrics` computes every registered
one). The thresholds the definitions quote are here, with the metrics.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

from forceimpedance.errors import ParameterError

CONTACT_N = 0.5  # N, a force above this counts as contact (5x the force sensor noise)
CAP_MARGIN = (0.05, 1.0)  # a cap violation: fe > fd (1 + 5 %) + 1 N (noise, quantisation)
SETTLE_BAND = 0.05  # settled: within 5 % of the steady force (at least +-1 N)
SETTLE_BAND_FINE = 0.02  # settling_2pct_s: within 2 % of the steady force (at least 0.4 N)
SETTLE_FLOOR = 20.0  # N, the settling bands are relative to at least this force
CAP_GRACE = 0.2  # s after the first contact not counted by cap_violation_after_s
#: s after the first contact not counted by cap_violation_after_0p1_s and
#: cap_violation_after_0p4_s: the same count with a shorter and a longer grace window
CAP_GRACE_SHORT, CAP_GRACE_LONG = 0.1, 0.4
CHATTER_WINDOW = 0.02  # s, moving mean removed before the chatter RMS
IMPACT_WINDOW = 0.3  # s after the first contact: impact_peak_N (the comparison's)
SCENARIO_IMPACT_WINDOW = 0.5  # s after the first contact: impact_force_peak_N (scenarios')
FREE_DELAY = 1.0  # s after the last contact: the free-space window of the scenarios

#: The reports that give metrics: kind -> what gives it.
KINDS = {
    "contact": "the comparison (fic compare, docs/benchmarks.md): every case, every "
               "controller",
    "case1": 'a scenario with metrics.kind = "case1" (force limited impedance control '
             "over a hump)",
    "case2": 'a scenario with metrics.kind = "case2" (position limited force control)',
    "generic": "a scenario without a metrics kind (any run)",
    "arm": "an arm scenario, besides its kind's",
    "status": "every scenario run and sweep point (the contact status)",
    "run": "fic run and fic reproduce (the run's timing)",
}  # fmt: skip

#: Which way is better: ``lower``, ``higher``, ``fd`` (closer to the force limit or the
#: desired force), ``zero`` (closer to 0: a signed error), ``none`` (a quantity, not a
#: score).
BETTER = ("lower", "higher", "fd", "zero", "none")

#: The unit a name's suffix states (a metric's name ends with its unit's suffix).
SUFFIXES = {"N": "_N", "mm": "_mm", "s": "_s", "%": "_pct", "mrad": "_mrad", "kg": "_kg"}

_NAME = re.compile(r"^[a-z][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Metric:
    """One metric.

    Parameters
    ----------
    name : str
        The key in a metrics dict, ending with its unit's suffix (:data:`SUFFIXES`:
        ``_N``, ``_mm``, ``_s``, ``_pct``, ``_mrad``, ``_kg``; none for a count or a
        status).
    unit : str
        The unit (``N``, ``mm``, ``s``, ``%``, ``mrad``, ``kg``; ``""``: a count or a
        status).
    label : str
        The comparison's short column heading, without the unit (``impact``); empty: not in
        its Markdown tables.
    definition : str
        What it measures, one clause.
    better : str
        Which way is better (:data:`BETTER`).
    kinds : tuple of str
        The reports that give it (:data:`KINDS`).
    compute : callable, optional
        ``compute(run) -> float | int | None`` on a
        :class:`~forceimpedance.studies.metrics.ContactRun` (the comparison's metrics;
        None: undefined for that run).
    """

    name: str
    unit: str
    label: str
    definition: str
    better: str = "lower"
    kinds: tuple[str, ...] = ("contact",)
    compute: Callable | None = None

    def __post_init__(self) -> None:
        if not _NAME.match(self.name):
            raise ParameterError(f"metric name must be a letter, then letters, digits and "
                                 f"underscores, got {self.name!r}")  # fmt: skip
        if self.unit and not self.name.endswith(SUFFIXES.get(self.unit, "\0")):
            raise ParameterError(f"metric {self.name}: its name must end with its unit's "
                                 f"suffix {SUFFIXES.get(self.unit)!r} (unit {self.unit!r}; "
                                 f"units: {', '.join(SUFFIXES)})")  # fmt: skip
        if self.better not in BETTER:
            raise ParameterError(f"metric {self.name}: better must be one of "
                                 f"{', '.join(BETTER)}, got {self.better!r}")  # fmt: skip
        unknown = [k for k in self.kinds if k not in KINDS]
        if unknown or not self.kinds:
            raise ParameterError(f"metric {self.name}: kinds must be some of "
                                 f"{', '.join(KINDS)}, got {self.kinds!r}")  # fmt: skip

    @property
    def heading(self) -> str:
        """The column heading with its unit, ``impact [N]``."""
        return f"{self.label} [{self.unit}]" if self.unit else self.label

    @property
    def axis_label(self) -> str:
        """The name with its unit, for a figure's axis: ``impact_peak_N [N]``."""
        return f"{self.name} [{self.unit}]" if self.unit else self.name


_REGISTRY: dict[str, Metric] = {}


def _load() -> None:
    """The package's metrics, registered where they are computed (imported on first use)."""
    import forceimpedance.studies.metrics  # noqa: F401


def percent_of(value: float, reference: float) -> float | None:
    """``100 value / reference`` [%], or None (undefined) when ``reference`` is zero: a
    metric relative to a force limit of 0 N ("touch nothing") or a prediction of 0 N has
    no value, and is never a division by zero or a NaN.

    Parameters
    ----------
    value : float
        The quantity [its unit].
    reference : float
        What it is relative to [the same unit].

    Returns
    -------
    float or None
        The percentage [%], None when undefined.
    """
    if reference == 0.0 or not math.isfinite(reference):
        return None
    return 100.0 * value / reference


def clean(metrics: dict) -> dict:
    """``metrics`` with each negative zero made 0.0 (a metric that is zero prints ``0``, not
    ``-0``) and each non-finite number made None: undefined (a metric is a number or None,
    never NaN or inf, which JSON cannot hold).

    Parameters
    ----------
    metrics : dict
        Metric name to value.

    Returns
    -------
    dict
        The same dict, changed in place.
    """
    for key, value in metrics.items():
        if isinstance(value, float):
            metrics[key] = value + 0.0 if math.isfinite(value) else None  # -0.0 + 0.0 = 0.0
    return metrics


def format_metric(value, spec: str = ".6g") -> str:
    """How a table shows a metric: a float with ``spec``, None as ``undefined``, anything
    else as it is (``-0`` never appears: :func:`clean`).

    Parameters
    ----------
    value : float, int, str or None
        The metric [its unit, the suffix of its name: ``_N``, ``_mm``, ``_pct``].
    spec : str
        The format of a float (default ``.6g``).

    Returns
    -------
    str
    """
    if value is None:
        return "undefined"
    if isinstance(value, float):
        return format(value + 0.0, spec)
    return str(value)



def register(metric: Metric) -> Metric:
    """Add a metric to the registry (in order: the comparison's columns follow it).

    Parameters
    ----------
    metric : Metric
        The metric; a ``"contact"`` metric needs its ``compute``.

    Returns
    -------
    Metric
        ``metric``.

    Raises
    ------
    ParameterError
        If a metric of that name is registered already, or a contact metric has no
        ``compute``.
    """
    if metric.name in _REGISTRY:
        raise ParameterError(f"metric {metric.name} is registered already")
    if "contact" in metric.kinds and metric.compute is None:
        raise ParameterError(f"metric {metric.name}: a contact metric needs its compute")
    _REGISTRY[metric.name] = metric
    return metric


def get(name: str) -> Metric:
    """The registered metric ``name``.

    Parameters
    ----------
    name : str
        A metric's name.

    Returns
    -------
    Metric

    Raises
    ------
    ParameterError
        If no metric of that name is registered (the message lists them).
    """
    _load()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ParameterError(f"unknown metric {name!r}; registered: "
                             f"{', '.join(_REGISTRY)}") from None  # fmt: skip


def find(name: str) -> Metric | None:
    """The registered metric ``name``, or None.

    Parameters
    ----------
    name : str
        A metric's name.

    Returns
    -------
    Metric or None
    """
    _load()
    return _REGISTRY.get(name)


def metrics(kind: str | None = None) -> tuple[Metric, ...]:
    """The registered metrics (those ``kind`` gives), in registration order.

    Parameters
    ----------
    kind : str, optional
        One of :data:`KINDS` (default: every metric).

    Returns
    -------
    tuple of Metric
    """
    _load()
    if kind is not None and kind not in KINDS:
        raise ParameterError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    return tuple(m for m in _REGISTRY.values() if kind is None or kind in m.kinds)


def order(names) -> list[str]:
    """Metric names in a table's column order.

    Parameters
    ----------
    names : iterable of str
        Metric names.

    Returns
    -------
    list of str
        The registered ones first, in registration order, then the others sorted.
    """
    _load()
    names = set(names)
    known = [n for n in _REGISTRY if n in names]
    return known + sorted(names - set(known))


def markdown(title: str = "Metrics") -> str:
    """The documentation's metrics page: one table per report (:data:`KINDS`).

    Parameters
    ----------
    title : str
        The page's title.

    Returns
    -------
    str
    """
    _load()
    arrows = {"lower": "lower", "higher": "higher", "fd": "closer to fd", "zero": "closer to 0",
              "none": "-"}
    lines = [f"# {title}", "",
             "Generated from the metrics registry (`forceimpedance.studies.metric_registry`); "
             "do not edit by hand. A metric's name ends with its unit; undefined metrics "
             "(no contact, no window) are empty in the tables and `undefined` in the "
             "command line's output.", ""]  # fmt: skip
    for kind, what in KINDS.items():
        lines += [f"## {kind}", "", f"Given by {what}.", "",
                  "| metric | unit | better | definition |", "|---|---|---|---|"]  # fmt: skip
        for m in metrics(kind):
            unit = m.unit or "-"
            lines.append(f"| `{m.name}` | {unit} | {arrows[m.better]} | {m.definition} |")
        lines.append("")
    return "\n".join(lines)
