"""A controller from a parameter file (TOML), for a user's own real-time loop.

The free-space dynamics are given under the names of ros2_control's admittance_controller
(``[admittance]``: ``mass``, ``damping_ratio``, ``stiffness``, per axis), so a tuned
admittance configuration carries over; the contact dynamics (``[contact]``, the new
impedance structure's eq. 5) default to the same values, and ``[force_limit]`` holds the
force loop (eq. 8), which ros2_control does not have. The keys are those of
:data:`forceimpedance.studies.schema.FORMATS` ("controller file")::

    controller = "force_impedance"
    period = 0.002                        # s

    [admittance]                          # ros2_control: admittance.*
    mass = [200, 200, 200, 2, 2, 2]       # kg, kg m^2
    stiffness = [1.8e5, 1.8e5, 1.8e5, 0, 0, 0]   # N/m, N m/rad; 0: an admittance axis
    damping = [1.2e4, 1.2e4, 1.2e4, 40, 40, 40]  # N s/m, N m s/rad (or damping_ratio)

    [force_limit]
    KF = [40, 40, 40, 0, 0, 0]            # 1/s; 0: no force limit on that axis
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.factory import build_controller
from forceimpedance.controllers.gains import DEFAULT_ALPHA, PAPER_KF, ForceLoop, Impedance
from forceimpedance.errors import ParameterError
from forceimpedance.studies import loader, schema

LAWS = ("force_impedance", "impedance")


def _axes(name: str, value: object) -> list[float]:
    if not (loader.is_number(value) or isinstance(value, list)):
        raise ParameterError(f"{name} must be a number or a list of numbers, got {value!r}")
    values = [value] if loader.is_number(value) else value
    return loader.number_list(name, values)


def _given(a: np.ndarray) -> float | list[float]:
    """One axis value as a number (its messages then carry no ``[0]``), several as a list."""
    return float(a[0]) if a.size == 1 else a.tolist()


def _dynamics(section: dict, where: str, letter: str, fallback: Impedance | None) -> Impedance:
    """Mass, damping and stiffness of one section (``letter``: "x" or "f"); every error
    names the key as written in the file (``[admittance] mass``), or, for a value taken
    from ``[admittance]``, where it came from."""
    loader.check_keys(section, schema.CONTROLLER_FREE.names(), f"[{where}]")
    if "damping" in section and "damping_ratio" in section:
        raise ParameterError(f"[{where}] gives damping and damping_ratio: give one of them")
    labels = {}

    def get(key: str, default: np.ndarray | None) -> np.ndarray:
        if key in section:
            labels[key] = f"[{where}] {key}"
            return np.asarray(_axes(f"[{where}] {key}", section[key]), dtype=float)
        if default is None:
            raise ParameterError(f"[{where}] needs {key}")
        labels[key] = f"[admittance] {key} (used for [{where}])"
        return default

    M = get("mass", None if fallback is None else fallback.M)
    K = get("stiffness", None if fallback is None else fallback.K)
    if "damping_ratio" in section:
        zeta = get("damping_ratio", None)
        n = max(M.size, K.size, zeta.size)
        M, K, zeta = (np.broadcast_to(a, n) if a.size == 1 else a for a in (M, K, zeta))
        if not (M.size == K.size == zeta.size):
            raise ParameterError(f"[{where}] mass, stiffness and damping_ratio differ in axes")
        if np.any(zeta <= 0.0):
            raise ParameterError(f"[{where}] damping_ratio must be > 0, got {zeta.tolist()}")
        zero = [i for i in range(n) if K[i] == 0.0]
        if zero:
            raise ParameterError(
                f"[{where}] damping_ratio gives no damping where stiffness is 0 (axes {zero}): "
                "give damping (N s/m; N m s/rad on rotational axes) instead"
            )
        # mass and stiffness are checked as such first (a negative mass: its own message)
        Impedance(_given(M), 1.0, _given(K), letter,
                  (labels["mass"], "damping", labels["stiffness"]))  # fmt: skip
        B = 2.0 * zeta * np.sqrt(M * K)
        labels["damping"] = f"[{where}] damping (2 damping_ratio sqrt(mass stiffness))"
    else:
        B = get("damping", None if fallback is None else fallback.B)
    return Impedance(_given(M), _given(B), _given(K), letter,
                     (labels["mass"], labels["damping"], labels["stiffness"]))  # fmt: skip


def load_controller(path: str | Path) -> Controller:
    """The controller a parameter file describes (module docstring for the format).

    Parameters
    ----------
    path : str or Path
        A TOML file.

    Returns
    -------
    Controller
        A :class:`~forceimpedance.laws.ForceImpedanceController`, or an
        :class:`~forceimpedance.laws.ImpedanceController`.

    Raises
    ------
    ParameterError
        If the file cannot be read, a key is unknown, a value is out of range, or a force
        limit is asked for on a zero-stiffness axis.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from forceimpedance.studies.controller_file import load_controller
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "ctrl.toml"
    >>> _ = f.write_text('[admittance]\\nmass = 200\\ndamping_ratio = 1\\nstiffness = 1.8e5\\n')
    >>> ctrl = load_controller(f)
    >>> ctrl.free.B, ctrl.force_loop.KF
    (array([12000.]), array([40.]))
    """
    data, label = loader.read(path, "controller")
    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    sections = {k: v for k, v in data.items() if isinstance(v, dict)}
    loader.check_keys(top, schema.CONTROLLER_TOP.names(), label)
    loader.check_keys(sections, {"admittance", "contact", "force_limit"}, label)
    law = loader.string("controller", top.get("controller", "force_impedance"), LAWS)
    period = loader.positive("period", top.get("period", 2e-3))
    if "admittance" not in sections:
        raise ParameterError(f"{label} needs an [admittance] section (mass, stiffness, ...)")
    free = _dynamics(sections["admittance"], "admittance", "x", None)
    contact = _dynamics(sections.get("contact", {}), "contact", "f", free)
    limit = sections.get("force_limit", {})
    loader.check_keys(limit, schema.CONTROLLER_FORCE_LIMIT.names(), "[force_limit]")
    KF = _axes("[force_limit] KF", limit.get("KF", PAPER_KF))
    alpha = _axes("[force_limit] alpha", limit.get("alpha", DEFAULT_ALPHA))
    if any(math.isinf(k) for k in KF):
        raise ParameterError(f"[force_limit] KF must be finite, got {KF}")
    try:  # the force loop's own checks, in the file's names
        ForceLoop(_given(np.array(KF)), _given(np.array(alpha)))
    except ParameterError as exc:
        raise ParameterError(f"[force_limit] {exc}") from None
    if law == "impedance":
        return build_controller(law, period, free)
    return build_controller(law, period, free, contact, KF=KF, alpha=alpha)
