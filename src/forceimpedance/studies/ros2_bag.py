"""A run as a ROS 2 bag: an MCAP file with the ROS 2 message definitions embedded.

:func:`write_mcap` writes a :class:`~forceimpedance.sim.result.SimulationResult` of the
1-dof plant, the RCID or the MuJoCo arm as CDR-encoded ROS 2 messages (the ``ros2``
profile of MCAP), readable without ROS: PlotJuggler, Foxglove, rerun's MCAP import and
``mcap``'s Python reader with ``mcap_ros2``'s decoder. Each message's definition is in the
file (the concatenated ``.msg`` text ROS 2 writes into its bags), so no ROS package is
needed to decode it.

Topics (every header's ``frame_id`` is ``"task"``, stamps are the run's time from its
start, SI units):

* ``/wrench/measured`` (geometry_msgs/msg/WrenchStamped): the wrench the controller read
  (``fe_meas``) [N, N m];
* ``/wrench/contact`` (WrenchStamped): the simulated contact force on the tool (``fe``),
  force only (the record has no contact torque: the torque is 0);
* ``/force_limit`` (WrenchStamped): ``fd`` on ``force.z`` [N], the other components 0
  (only the normal axis has a limit); for a law whose ``fd`` is a desired force (the
  baselines) the topic is ``/force_setpoint``; absent when the run has no ``fd``;
* ``/pose/reference`` (geometry_msgs/msg/PoseStamped): the desired pose ``xd`` [m], its
  orientation the task frame's (the runs hold the orientation);
* ``/pose/compliant_reference`` (PoseStamped): the controller's compliant reference
  ``x_ref`` [m, its rotation vector as a quaternion]; absent for the RCID, whose record
  does not hold it;
* ``/pose/measured`` (PoseStamped): the pose the controller was given: 1-dof ``x``; RCID
  the observer's estimate ``xhat`` (from the leg sensors); arm the tcp's (``tip``,
  ``rot``, read from MuJoCo);
* ``/pose/tip`` (PoseStamped): the RCID's true tool-tip pose (``tip``, ``rot``);
* ``/controller/state`` (``forceimpedance_msgs/msg/<Law>State``, e.g.
  ``ForceImpedanceState`` for ``force_impedance``): the controller's internals, one
  value per task axis in each array (:func:`state_definition`).

Frames: the task frame of each plant, z along the inward surface normal (a pushing
contact force is positive along z): 1-dof, its one axis is z (its ``x`` is written as
``position.z``, its force as ``force.z``); RCID, the surface frame W (x the sliding
direction); arm, the task frame of :mod:`forceimpedance.spatial` (x the sliding
direction, base x; z the inward normal, base -z). Orientations are the recorded rotation
vectors (axis times angle [rad], in the task frame) as unit quaternions.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from forceimpedance import __version__
from forceimpedance.controllers.registry import Law
from forceimpedance.errors import ParameterError

if TYPE_CHECKING:  # the simulators (and numba) load when a run is written, not on import
    from forceimpedance.sim.result import SimulationResult

#: The frame every message's header names.
FRAME = "task"
#: The package of the controller-state messages.
PACKAGE = "forceimpedance_msgs"
#: The task axes of the 6-axis plants, in the controller's order.
AXES6 = ("x", "y", "z", "rx", "ry", "rz")
_SEP = "=" * 80

# The ROS 2 definitions the bag's messages use (their fields and defaults as in ROS 2's
# common_interfaces and rcl_interfaces; the comments are this package's).
_DEFS = {
    "builtin_interfaces/Time": """\
# A time: seconds and nanoseconds (here: from the run's start).
int32 sec
uint32 nanosec""",
    "std_msgs/Header": """\
# Stamp and coordinate frame of the data that follows.
builtin_interfaces/Time stamp
string frame_id""",
    "geometry_msgs/Vector3": """\
# A vector in free space.
float64 x
float64 y
float64 z""",
    "geometry_msgs/Wrench": """\
# Force [N] and torque [N m].
Vector3 force
Vector3 torque""",
    "geometry_msgs/Point": """\
# A position [m].
float64 x
float64 y
float64 z""",
    "geometry_msgs/Quaternion": """\
# An orientation as a unit quaternion (x, y, z, w).
float64 x 0
float64 y 0
float64 z 0
float64 w 1""",
    "geometry_msgs/Pose": """\
# A position and an orientation.
Point position
Quaternion orientation""",
    "geometry_msgs/WrenchStamped": """\
# A wrench with its stamp and frame.
std_msgs/Header header
Wrench wrench""",
    "geometry_msgs/PoseStamped": """\
# A pose with its stamp and frame.
std_msgs/Header header
Pose pose""",
}
_DEPENDS = {
    "std_msgs/Header": ("builtin_interfaces/Time",),
    "geometry_msgs/Wrench": ("geometry_msgs/Vector3",),
    "geometry_msgs/Pose": ("geometry_msgs/Point", "geometry_msgs/Quaternion"),
    "geometry_msgs/WrenchStamped": ("std_msgs/Header", "geometry_msgs/Wrench"),
    "geometry_msgs/PoseStamped": ("std_msgs/Header", "geometry_msgs/Pose"),
}
WRENCH = "geometry_msgs/msg/WrenchStamped"
POSE = "geometry_msgs/msg/PoseStamped"

# What each internal of the state message is [translational unit | rotational unit].
_COMMON_FIELDS = (
    ("fe_meas", "the contact wrench the controller read [N | N m]"),
    ("acc_ref", "the acceleration reference to the inner loop [m/s^2 | rad/s^2]"),
    ("x_ref", "the compliant position reference [m | rad] (empty: not recorded, the RCID)"),
)


def _short(datatype: str) -> str:
    """``pkg/msg/Name`` -> ``pkg/Name`` (the name in a definition's ``MSG:`` line)."""
    pkg, _, name = datatype.split("/")
    return f"{pkg}/{name}"


def _concatenated(top: str, text: str, deps: tuple[str, ...]) -> str:
    """The definition of ``top`` followed by every definition it uses, each once, in the
    concatenated format of ROS 2 bags (``MSG: pkg/Name`` after a line of ``=``)."""
    order: list[str] = []

    def visit(name: str) -> None:
        for dep in _DEPENDS.get(name, ()):
            if dep not in order:
                order.append(dep)
                visit(dep)

    for dep in deps:
        if dep not in order:
            order.append(dep)
            visit(dep)
    parts = [text] + [f"{_SEP}\nMSG: {name}\n{_DEFS[name]}" for name in order]
    return "\n".join(parts) + "\n"


def ros_definition(datatype: str) -> str:
    """The full (concatenated) ROS 2 definition of a standard message the bags use.

    Parameters
    ----------
    datatype : str
        ``"geometry_msgs/msg/WrenchStamped"`` or ``"geometry_msgs/msg/PoseStamped"``.

    Returns
    -------
    str
        Its ``.msg`` text and those of every message it uses.
    """
    short = _short(datatype)
    return _concatenated(short, _DEFS[short], _DEPENDS[short])


def state_type(law: Law) -> str:
    """The ROS type of ``law``'s state messages: ``forceimpedance_msgs/msg/<Law>State``,
    the law's name in CamelCase (one type per law: the fields are the law's signals).

    Parameters
    ----------
    law : Law
        The law.

    Returns
    -------
    str
    """
    return f"{PACKAGE}/msg/{''.join(w.capitalize() for w in law.name.split('_'))}State"


def state_definition(law: Law) -> str:
    """The ``.msg`` definition of ``law``'s controller-state message, with the units in
    comments, followed by the definitions it uses (concatenated).

    Every array holds one value per task axis, in the order of ``axes``: the measured
    wrench and the acceleration reference the controller computed, its compliant
    position reference, and the law's recorded signals (:attr:`Law.signals`, its state
    before each step, in its units on a translational axis; on a rotational one the
    matching rotational unit).

    Parameters
    ----------
    law : Law
        The law.

    Returns
    -------
    str
    """
    from forceimpedance.sim.rcid import ROTATIONAL_UNIT

    lines = [
        f"# The controller's internals at one sample of a forceimpedance run, law {law.name}:",
        "# one value per task axis in each array, in the order of `axes`. Units: [unit on",
        "# a translational axis x y z | unit on a rotational axis rx ry rz].",
        "std_msgs/Header header",
        "float64 t  # the sample's time from the run's start [s] (the stamp is it to the ns)",
        "string[] axes  # the task axes: x y z rx ry rz, or z alone (the 1-dof plant)",
    ]
    for name, text in _COMMON_FIELDS:
        lines.append(f"float64[] {name}  # {text}")
    for name in law.signals:
        unit = law.units.get(name, "") or "-"
        rot = ROTATIONAL_UNIT.get(unit, unit)
        lines.append(f"float64[] {name}  # the law's state {name} before the step "
                     f"[{unit} | {rot}]")  # fmt: skip
    lines += [
        "uint32 fault_z  # fault bits of the normal axis z (1 invalid input, 2 stale force,",
        "                # 4 force sensor saturated, 8 actuator saturated, 16 safe stop)",
        "uint32 fault_any  # the fault bits of every axis, or-ed",
    ]
    return _concatenated(state_type(law), "\n".join(lines), ("std_msgs/Header",))


def detect_plant(result: SimulationResult) -> str:
    """The plant that recorded ``result``, from its signals: ``"rcid"`` (leg forces),
    ``"arm"`` (joint angles) or ``"1dof"`` (``x`` and ``fe``).

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    str

    Raises
    ------
    ParameterError
        If the signals are none of these plants'.
    """
    names = set(result.names)
    if "leg_force_0" in names:
        return "rcid"
    if "q_0" in names:
        return "arm"
    if {"x", "fe", "xd"} <= names:
        return "1dof"
    some = ", ".join(result.names[:8])
    raise ParameterError(f"result must be a run of the 1-dof plant, the RCID or the arm (its "
                         f"signals name none of them: {some}, ...)")  # fmt: skip


def _law(law) -> Law:
    if isinstance(law, Law):
        return law
    if isinstance(law, str):
        from forceimpedance.controllers import registry

        return registry.get(law)
    inner = getattr(getattr(law, "law", None), "law", None) or getattr(law, "law", None)
    if isinstance(inner, Law):  # a run (run.law.law) or a controller (ctrl.law)
        return inner
    raise ParameterError(f"law must be a registered law's name, a Law, a controller or a "
                         f"run, got {type(law).__name__}")  # fmt: skip


def _rotvec_quaternions(rv: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of the rotation vectors ``rv`` (n, 3) [rad]."""
    if not np.any(rv):
        q = np.zeros((rv.shape[0], 4))
        q[:, 3] = 1.0
        return q
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(rv).as_quat()


def topics(result: SimulationResult, law, plant: str | None = None) -> dict:
    """The bag's topics of ``result``: topic -> (type, one column per message field).

    Parameters
    ----------
    result : SimulationResult
        A run of the 1-dof plant, the RCID or the arm.
    law : Law, str, controller or run
        The run's law (a registered name, a :class:`Law`, the controller or the run).
    plant : str, optional
        ``"1dof"``, ``"rcid"`` or ``"arm"`` (default: :func:`detect_plant`).

    Returns
    -------
    dict
        ``{topic: (datatype, {field path: np.ndarray})}``: every value that topic's
        messages carry, one row per sample (``"wrench.force.z"``, ``"pose.orientation.w"``,
        ``"x_delta"`` as an (n, axes) array, ...), the stamps apart.
    """
    law = _law(law)
    plant = detect_plant(result) if plant is None else plant
    if plant not in ("1dof", "rcid", "arm"):
        raise ParameterError(f"plant must be 1dof, rcid or arm, got {plant!r}")
    s = result.signals
    n = len(result)
    zero = np.zeros(n)

    def need(*names):
        missing = [k for k in names if k not in s]
        if missing:
            raise ParameterError(f"result has no signal {', '.join(missing)} (a {plant} run "
                                 "records it)")  # fmt: skip
        return [s[k] for k in names]

    def wrench(f, m=(zero, zero, zero)):
        keys = [f"wrench.{part}.{c}" for part in ("force", "torque") for c in "xyz"]
        return WRENCH, dict(zip(keys, [*f, *m], strict=True))

    def pose(p, rv=None):
        q = _rotvec_quaternions(np.zeros((n, 3)) if rv is None else np.column_stack(rv))
        keys = [f"pose.position.{c}" for c in "xyz"] + [f"pose.orientation.{c}" for c in "xyzw"]
        return POSE, dict(zip(keys, [*p, *q.T], strict=True))

    out = {}
    if plant == "1dof":
        axes = ("z",)
        out["/wrench/measured"] = wrench((zero, zero, *need("fe_meas")))
        out["/wrench/contact"] = wrench((zero, zero, *need("fe")))
        out["/pose/reference"] = pose((zero, zero, *need("xd")))
        out["/pose/compliant_reference"] = pose((zero, zero, *need("x_ref")))
        out["/pose/measured"] = pose((zero, zero, *need("x")))
        cols = {"fe_meas": need("fe_meas"), "acc_ref": need("acc_ref"), "x_ref": need("x_ref")}
        cols.update({k: need(k) for k in law.signals})
        fault_z = fault_any = need("fault")[0]
    else:
        axes = AXES6
        fm = need(*(f"fe_meas_{a}" for a in AXES6))
        out["/wrench/measured"] = wrench(fm[:3], fm[3:])
        out["/wrench/contact"] = wrench(need("fe_x", "fe_y", "fe_z"))
        out["/pose/reference"] = pose(need("xd_x", "xd_y", "xd_z"))
        tip, rot = need("tip_x", "tip_y", "tip_z"), need("rot_x", "rot_y", "rot_z")
        if plant == "arm":
            xr = need(*(f"x_ref_{a}" for a in AXES6))
            out["/pose/compliant_reference"] = pose(xr[:3], xr[3:])
            out["/pose/measured"] = pose(tip, rot)
        else:
            xh = need(*(f"xhat_{a}" for a in AXES6))
            out["/pose/measured"] = pose(xh[:3], xh[3:])
            out["/pose/tip"] = pose(tip, rot)
        x_ref = need(*(f"x_ref_{a}" for a in AXES6)) if plant == "arm" else []
        cols = {"fe_meas": fm, "acc_ref": need(*(f"acc_ref_{a}" for a in AXES6)), "x_ref": x_ref}
        cols.update({k: need(*(f"{k}_{a}" for a in AXES6)) for k in law.signals})
        fault_z, fault_any = need("fault_z", "fault_any")
    if "fd" in s:
        name = "/force_setpoint" if law.setpoint else "/force_limit"
        out[name] = wrench((zero, zero, s["fd"]))
    state = {"t": s["t"], "axes": axes}
    for k, c in cols.items():
        state[k] = np.column_stack(c) if c else np.zeros((n, 0))
    state["fault_z"], state["fault_any"] = _bits(fault_z), _bits(fault_any)
    out["/controller/state"] = (state_type(law), state)
    return out


def _bits(x: np.ndarray) -> np.ndarray:
    """Recorded fault words (floats) as integers (they are whole numbers 0..31)."""
    b = x.astype(np.int64)
    if not np.array_equal(b, x):
        raise ParameterError("fault signals must hold whole numbers (fault bits)")
    return b


def _nest(paths: dict, row: int) -> dict:
    """The message (nested dicts) of sample ``row`` from its field paths' columns."""
    msg: dict = {}
    for path, col in paths.items():
        node = msg
        *parents, leaf = path.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = col[row]
    return msg


def _stamps(t: np.ndarray) -> list[int]:
    """Nanoseconds from the run's start of each sample time ``t`` [s] (rounded)."""
    ns = np.rint(t * 1e9)
    if ns.size and (ns[0] < 0 or np.any(np.diff(ns) < 0)):
        raise ParameterError("result's times must start at 0 or later and not decrease")
    return [int(x) for x in ns]


def check_available() -> None:
    """Refuse (ParameterError) when the packages that write bags are not installed; a
    command calls it before its run.

    Raises
    ------
    ParameterError
        If ``mcap-ros2-support`` (the ``ros2`` extra) cannot be imported.
    """
    _import_mcap_ros2()


def _import_mcap_ros2():
    try:
        from mcap.writer import CompressionType
        from mcap_ros2.writer import Writer
    except ImportError:
        raise ParameterError("writing a ROS 2 bag needs the mcap-ros2-support package: "
                             "pip install 'forceimpedance[ros2]'") from None  # fmt: skip
    return Writer, CompressionType


def write_mcap(result: SimulationResult, path: str | os.PathLike, law, plant: str | None = None,
               every: int = 1, metadata: Mapping[str, str] | None = None) -> Path:  # fmt: skip
    """Write ``result`` as a ROS 2 bag (MCAP, ``ros2`` profile, definitions embedded).

    The topics, types, frames and units are the module's (:mod:`.ros2_bag`); the
    controller's internals are ``/controller/state``, of the law's type
    (:func:`state_type`, :func:`state_definition`). A file's metadata record
    ``forceimpedance`` holds the plant, the law, the package version, the frame and the
    run's ``meta`` (as JSON). The file is written under a temporary name and renamed
    (never left half written).

    Parameters
    ----------
    result : SimulationResult
        A run of the 1-dof plant, the RCID or the arm.
    path : str or path-like
        The ``.mcap`` file (replaced if it exists).
    law : Law, str, controller or run
        The run's law: a registered name, a :class:`~forceimpedance.laws.Law`, the
        controller, or the run (``run.law.law``).
    plant : str, optional
        ``"1dof"``, ``"rcid"`` or ``"arm"`` (default: from the signals, :func:`detect_plant`).
    every : int
        Write every ``every``-th sample, >= 1.
    metadata : mapping of str to str, optional
        More entries of the metadata record.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ParameterError
        If mcap-ros2-support is not installed (the ``ros2`` extra), ``every`` is not an
        integer >= 1, the result lacks a signal its plant records, or ``path`` cannot be
        written.
    """
    if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
        raise ParameterError(f"every must be an integer >= 1 (samples), got {every!r}")
    law = _law(law)
    Writer, CompressionType = _import_mcap_ros2()
    plant = detect_plant(result) if plant is None else plant
    spec = topics(result, law, plant)
    rows = range(0, len(result), int(every))
    stamps = _stamps(result.signals["t"])
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"path must be a file, got {str(path)!r} (a folder)")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        from mcap import writer as _mw

        compression = CompressionType.LZ4 if _mw.lz4 is not None else CompressionType.NONE
        with open(tmp, "wb") as fh:
            w = Writer(fh, compression=compression)
            _write(w, spec, law, rows, stamps)
            info = {"plant": plant, "law": law.name, "forceimpedance": __version__,
                    "frame_id": FRAME, "time": "from the run's start",
                    "meta": json.dumps(result.meta, default=str)}  # fmt: skip
            w.add_metadata("forceimpedance", {**info, **dict(metadata or {})})
            w.finish()
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise ParameterError(f"path must be a file you may write, got {str(path)!r} "
                             f"({exc.strerror or exc})") from None  # fmt: skip
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _write(w, spec: dict, law: Law, rows: range, stamps: list[int]) -> None:
    """Every topic's messages (in time order across topics) into the writer ``w``."""
    schemas = {}
    for datatype, _ in spec.values():
        if datatype not in schemas:
            text = state_definition(law) if datatype.startswith(PACKAGE) else \
                ros_definition(datatype)  # fmt: skip
            schemas[datatype] = w.register_msgdef(datatype, text)
    lists = {}
    for topic, (_, cols) in spec.items():
        if topic == "/controller/state":
            lists[topic] = {k: (c if k == "axes" else c.tolist()) for k, c in cols.items()}
        else:
            lists[topic] = {k: c.tolist() for k, c in cols.items()}
    seq = 0
    for i in rows:
        ns = stamps[i]
        header = {"stamp": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000},
                  "frame_id": FRAME}  # fmt: skip
        for topic, (datatype, _) in spec.items():
            cols = lists[topic]
            if topic == "/controller/state":
                msg = {k: (list(c) if k == "axes" else c[i]) for k, c in cols.items()}
            else:
                msg = _nest(cols, i)
            msg["header"] = header
            w.write_message(topic, schemas[datatype], msg, log_time=ns, publish_time=ns,
                            sequence=seq)  # fmt: skip
            seq += 1
