"""Runs as ROS 2 bags (forceimpedance.studies.ros2_bag, fic run --mcap): read back with
mcap's reader and mcap_ros2's decoder, every value of every topic equals the result's
signal it stands for (float64 exactly), the topics, types, counts, stamps, frames and the
embedded definitions; the package imports without mcap; a missing extra is one line."""

from __future__ import annotations

import csv
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import forceimpedance as fi
from forceimpedance.cli import main
from forceimpedance.plants.onedof.sensor import ForceSensor
from forceimpedance.sim import Waypoints
from forceimpedance.studies import ros2_bag
from forceimpedance.studies.scenario import load

mcap_reader = pytest.importorskip("mcap.reader")
decoder = pytest.importorskip("mcap_ros2.decoder")

AXES6 = ("x", "y", "z", "rx", "ry", "rz")

# The ROS 2 definitions' fields (type, name), as the ROS 2 interfaces define them
# (common_interfaces, rcl_interfaces): what a ROS 2 reader expects of each type.
ROS2_FIELDS = {
    "geometry_msgs/WrenchStamped": [("std_msgs/Header", "header"), ("Wrench", "wrench")],
    "geometry_msgs/PoseStamped": [("std_msgs/Header", "header"), ("Pose", "pose")],
    "geometry_msgs/Wrench": [("Vector3", "force"), ("Vector3", "torque")],
    "geometry_msgs/Vector3": [("float64", "x"), ("float64", "y"), ("float64", "z")],
    "geometry_msgs/Pose": [("Point", "position"), ("Quaternion", "orientation")],
    "geometry_msgs/Point": [("float64", "x"), ("float64", "y"), ("float64", "z")],
    "geometry_msgs/Quaternion": [("float64", c) for c in "xyzw"],
    "std_msgs/Header": [("builtin_interfaces/Time", "stamp"), ("string", "frame_id")],
    "builtin_interfaces/Time": [("int32", "sec"), ("uint32", "nanosec")],
}


def _fields(text: str) -> list[tuple[str, str]]:
    """(type, name) of each field line of one .msg text (comments and defaults dropped)."""
    out = []
    for line in text.splitlines():
        line = line.split("#")[0].strip()
        if line:
            typ, name = line.split()[:2]
            out.append((typ, name))
    return out


def _split(definition: str) -> dict:
    """A concatenated definition -> {name or None (the top level): .msg text}."""
    parts = definition.split("=" * 80 + "\n")
    out = {None: parts[0]}
    for part in parts[1:]:
        head, _, body = part.partition("\n")
        assert head.startswith("MSG: ")
        out[head[5:]] = body
    return out


def read_bag(path):
    """{topic: [(log_time, publish_time, decoded message)]}, the schemas by topic and
    the metadata records."""
    msgs, schemas = {}, {}
    with open(path, "rb") as fh:
        reader = mcap_reader.make_reader(fh, decoder_factories=[decoder.DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count == sum(
            summary.statistics.channel_message_counts.values())  # fmt: skip
        for schema, channel, message, msg in reader.iter_decoded_messages():
            msgs.setdefault(channel.topic, []).append((message.log_time, message.publish_time,
                                                       msg))  # fmt: skip
            schemas[channel.topic] = schema
            assert channel.message_encoding == "cdr" and schema.encoding == "ros2msg"
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert reader.get_header().profile == "ros2"
    return msgs, schemas, meta


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _vec(msgs, get) -> np.ndarray:
    return np.array([get(m) for _, _, m in msgs])


def check_bag(path, res, law, plant, every=1):
    """Every topic of the bag at ``path`` against the result's signals."""
    msgs, schemas, meta = read_bag(path)
    s = res.signals
    rows = np.arange(0, len(res), every)
    n = rows.size
    expected = {"/wrench/measured", "/wrench/contact", "/pose/reference", "/pose/measured",
                "/controller/state"}  # fmt: skip
    if plant != "rcid":
        expected.add("/pose/compliant_reference")
    if plant == "rcid":
        expected.add("/pose/tip")
    if "fd" in s:
        expected.add("/force_setpoint" if law.setpoint else "/force_limit")
    assert set(msgs) == expected
    camel = "".join(w.capitalize() for w in law.name.split("_"))
    for topic, items in msgs.items():
        assert len(items) == n, topic
        name = schemas[topic].name
        if topic == "/controller/state":
            assert name == f"forceimpedance_msgs/msg/{camel}State"
        elif topic.startswith("/pose"):
            assert name == "geometry_msgs/msg/PoseStamped"
        else:
            assert name == "geometry_msgs/msg/WrenchStamped"
        # the embedded definitions: complete, and the standard ones as ROS 2 defines them
        parts = _split(schemas[topic].data.decode())
        short = name.replace("/msg/", "/")
        for sub, text in parts.items():
            key = short if sub is None else sub
            if key in ROS2_FIELDS:
                assert _fields(text) == ROS2_FIELDS[key], key
        needed = {"std_msgs/Header", "builtin_interfaces/Time"}
        if short in ("geometry_msgs/WrenchStamped", "geometry_msgs/PoseStamped"):
            needed |= ({"geometry_msgs/Wrench", "geometry_msgs/Vector3"} if "Wrench" in short
                       else {"geometry_msgs/Pose", "geometry_msgs/Point",
                             "geometry_msgs/Quaternion"})  # fmt: skip
        assert set(parts) - {None} == needed, topic
        # stamps: the run's time from its start, to the ns; log and publish time the same
        ns = np.array([_stamp_ns(m) for _, _, m in items])
        assert np.array_equal(ns, np.rint(s["t"][rows] * 1e9).astype(np.int64)), topic
        assert [lt for lt, _, _ in items] == ns.tolist()
        assert [pt for _, pt, _ in items] == ns.tolist()
        assert {m.header.frame_id for _, _, m in items} == {"task"}

    def wrench(topic, force, torque=None):
        items = msgs[topic]
        for c, sig in zip("xyz", force, strict=True):
            got = _vec(items, lambda m, c=c: getattr(m.wrench.force, c))
            assert np.array_equal(got, sig[rows] if sig is not None else np.zeros(n)), (topic, c)
        for c, sig in zip("xyz", torque or (None,) * 3, strict=True):
            got = _vec(items, lambda m, c=c: getattr(m.wrench.torque, c))
            assert np.array_equal(got, sig[rows] if sig is not None else np.zeros(n)), (topic, c)

    def pose(topic, pos, rotvec=None):
        items = msgs[topic]
        for c, sig in zip("xyz", pos, strict=True):
            got = _vec(items, lambda m, c=c: getattr(m.pose.position, c))
            assert np.array_equal(got, sig[rows] if sig is not None else np.zeros(n)), (topic, c)
        q = _vec(items, lambda m: [getattr(m.pose.orientation, c) for c in "xyzw"])
        assert np.allclose(np.linalg.norm(q, axis=1), 1.0, rtol=0, atol=1e-15)
        rv = np.zeros((n, 3)) if rotvec is None else np.column_stack([r[rows] for r in rotvec])
        # the quaternion stands for the recorded rotation vector (to rounding)
        back = Rotation.from_quat(q) * Rotation.from_rotvec(rv).inv()
        assert np.max(back.magnitude()) < 1e-12, topic
        if rotvec is None:
            assert np.array_equal(q, np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))

    state = msgs["/controller/state"]
    assert np.array_equal(_vec(state, lambda m: m.t), s["t"][rows])
    if plant == "1dof":
        wrench("/wrench/measured", (None, None, s["fe_meas"]))
        wrench("/wrench/contact", (None, None, s["fe"]))
        pose("/pose/reference", (None, None, s["xd"]))
        pose("/pose/compliant_reference", (None, None, s["x_ref"]))
        pose("/pose/measured", (None, None, s["x"]))
        per_axis = {k: [s[k]] for k in ("fe_meas", "acc_ref", "x_ref", *law.signals)}
        assert {tuple(m.axes) for _, _, m in state} == {("z",)}
        fault_z = fault_any = s["fault"]
    else:
        fm = [s[f"fe_meas_{a}"] for a in AXES6]
        wrench("/wrench/measured", fm[:3], fm[3:])
        wrench("/wrench/contact", (s["fe_x"], s["fe_y"], s["fe_z"]))
        pose("/pose/reference", (s["xd_x"], s["xd_y"], s["xd_z"]))
        tip = (s["tip_x"], s["tip_y"], s["tip_z"])
        rot = (s["rot_x"], s["rot_y"], s["rot_z"])
        per_axis = {k: [s[f"{k}_{a}"] for a in AXES6] for k in ("fe_meas", "acc_ref",
                                                                 *law.signals)}  # fmt: skip
        if plant == "arm":
            xr = [s[f"x_ref_{a}"] for a in AXES6]
            pose("/pose/compliant_reference", xr[:3], xr[3:])
            pose("/pose/measured", tip, rot)
            per_axis["x_ref"] = xr
        else:
            xh = [s[f"xhat_{a}"] for a in AXES6]
            pose("/pose/measured", xh[:3], xh[3:])
            pose("/pose/tip", tip, rot)
            assert all(list(m.x_ref) == [] for _, _, m in state)  # not recorded
        assert {tuple(m.axes) for _, _, m in state} == {AXES6}
        fault_z, fault_any = s["fault_z"], s["fault_any"]
    if "fd" in s:
        wrench("/force_setpoint" if law.setpoint else "/force_limit", (None, None, s["fd"]))
    for k, sigs in per_axis.items():
        got = np.array([list(getattr(m, k)) for _, _, m in state])
        assert np.array_equal(got, np.column_stack([x[rows] for x in sigs])), k
    assert np.array_equal(_vec(state, lambda m: m.fault_z), fault_z[rows])
    assert np.array_equal(_vec(state, lambda m: m.fault_any), fault_any[rows])
    info = meta["forceimpedance"]
    assert info["plant"] == plant and info["law"] == law.name and info["frame_id"] == "task"
    assert info["forceimpedance"] == fi.__version__
    return msgs, schemas


def _onedof(law="force_impedance"):
    ctrl = fi.controllers.build_controller(law, 2e-3, fi.paper_impedance(1))
    xd = Waypoints((0.0, 0.15, 0.3), (-1e-3, 2e-3, 2e-3))
    rates = fi.Rates(plant_dt=1e-3, inner_dt=1e-3, controller_dt=2e-3)  # 300 samples
    return ctrl, fi.simulate_1dof(ctrl, fi.ElasticSurface(2e5, 0.0), xd, fd=30.0,
                                  duration=0.3, rates=rates, inner_loop=fi.InnerLoop("ideal"),
                                  force_sensor=ForceSensor(noise=0.2, seed=4))  # fmt: skip


@pytest.mark.parametrize("law", ["force_impedance", "hybrid"])
def test_a_1dof_run_round_trips(law, tmp_path):
    ctrl, res = _onedof(law)
    assert res.fe.max() > 5.0  # in contact
    path = ros2_bag.write_mcap(res, tmp_path / "run.mcap", ctrl)
    check_bag(path, res, ctrl.law, "1dof")
    # every 7th sample, the law given by name
    ros2_bag.write_mcap(res, tmp_path / "every.mcap", law, every=7)
    check_bag(tmp_path / "every.mcap", res, ctrl.law, "1dof", every=7)


def test_an_rcid_run_round_trips(tmp_path):
    run = load("case1").with_overrides(["duration=0.3"]).build()
    res = run.simulate()
    assert np.any(res.rot_x != 0.0) and np.any(res.xhat_rx != 0.0)  # orientations exercised
    path = ros2_bag.write_mcap(res, tmp_path / "case1.mcap", run)
    msgs, _ = check_bag(path, res, run.law.law, "rcid")
    assert "/pose/compliant_reference" not in msgs


def test_a_short_arm_run_round_trips(tmp_path):
    run = load("arm_case1").with_overrides(["duration=0.15"]).build()
    res = run.simulate()
    assert np.any(res.rot_x != 0.0) and np.any(res.x_ref_rx != 0.0)
    path = ros2_bag.write_mcap(res, tmp_path / "arm.mcap", run, plant="arm")
    check_bag(path, res, run.law.law, "arm")


@pytest.mark.slow
def test_arm_case1_round_trips(tmp_path):
    """The whole arm_case1 (41 000 samples at 1 kHz, 7 topics: 84 s in all when timed,
    the simulation, the writing and the reading back each a third)."""
    run = load("arm_case1").build()
    res = run.simulate()
    path = ros2_bag.write_mcap(res, tmp_path / "arm_case1.mcap", run)
    check_bag(path, res, run.law.law, "arm")


@pytest.mark.parametrize(("law", "signals"), [
    ("force_impedance", {"x_delta": "[m | rad]", "u_push": "[m | rad]", "u_pull": "[m | rad]"}),
    ("hybrid", {"force_integral": "[N | N m]", "engaged": "[1 | 1]"}),
])  # fmt: skip
def test_the_state_definition_names_every_signal_with_its_unit(law, signals):
    law = fi.laws.get(law)
    text = ros2_bag.state_definition(law)
    top = _split(text)[None]
    fields = dict((name, typ) for typ, name in _fields(top))
    common = {"header": "std_msgs/Header", "t": "float64", "axes": "string[]",
              "fe_meas": "float64[]", "acc_ref": "float64[]", "x_ref": "float64[]"}  # fmt: skip
    assert fields == {**common, **dict.fromkeys(signals, "float64[]"), "fault_z": "uint32",
                      "fault_any": "uint32"}  # fmt: skip
    lines = {ln.split()[1]: ln for ln in top.splitlines() if ln and not ln.startswith("#")
             and not ln.startswith(" ")}  # fmt: skip
    for name, units in signals.items():
        assert units in lines[name], lines[name]
    assert "[N | N m]" in lines["fe_meas"] and "[s]" in lines["t"]
    camel = "".join(w.capitalize() for w in law.name.split("_"))
    assert ros2_bag.state_type(law) == f"forceimpedance_msgs/msg/{camel}State"


def test_fic_run_mcap(tmp_path, capsys, monkeypatch):
    import forceimpedance.plotting.rcid as panels

    monkeypatch.setattr(panels, "time_panels", lambda *a, **k: None)  # the figure: not here
    bag, out = tmp_path / "bags" / "case2.mcap", tmp_path / "out"  # bags/ created
    args = ["run", "case2", "--set", "duration=0.3", "--set", "metrics.force_phase=[0.0, 0.3]",
            "--every", "4", "--mcap", str(bag), "--out", str(out)]  # fmt: skip
    assert main(args) in (0, 3)
    assert f"wrote {bag}" in capsys.readouterr().out
    msgs, _, meta = read_bag(bag)
    with open(out / "case2.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    t = [float(r["t [s]"]) for r in rows]
    fe_z = [float(r["fe_z [N]"]) for r in rows]
    # the bag holds the CSV's samples (the same --every): stamps and the contact force
    state = msgs["/controller/state"]
    assert [m.t for _, _, m in state] == t
    assert [m.wrench.force.z for _, _, m in msgs["/wrench/contact"]] == fe_z
    assert meta["forceimpedance"]["plant"] == "rcid"


@pytest.mark.parametrize(("mcap", "words"), [
    ("{tmp}/file.txt/x.mcap", ["--mcap", "must be in a folder", "file.txt' is a file"]),
    ("{tmp}", ["--mcap", "must name a file", "(a folder)"]),
    ("", ["--mcap", "must name a .mcap file", "''"]),
])  # fmt: skip
def test_fic_run_mcap_bad_input(mcap, words, tmp_path, capsys):
    (tmp_path / "file.txt").write_text("")
    args = ["run", "case2", "--mcap", mcap.format(tmp=tmp_path), "--out", str(tmp_path / "o")]
    with pytest.raises(SystemExit) as info:
        main(args)
    assert info.value.code == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("fic: error: "), err
    for w in words:
        assert w in err[0], err


def test_without_the_extra_one_line_names_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "mcap_ros2", None)  # import mcap_ros2 fails
    monkeypatch.setitem(sys.modules, "mcap_ros2.writer", None)
    _, res = _onedof()
    with pytest.raises(fi.ParameterError, match=r"needs the mcap-ros2-support package: pip "
                                                r"install 'forceimpedance\[ros2\]'"):  # fmt: skip
        ros2_bag.write_mcap(res, tmp_path / "x.mcap", "force_impedance")
    assert not (tmp_path / "x.mcap").exists()
    out = tmp_path / "out"
    status = main(["run", "case2", "--set", "duration=0.3", "--mcap", str(tmp_path / "y.mcap"),
                   "--out", str(out)])  # fmt: skip
    assert status == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "forceimpedance[ros2]" in err[0], err
    assert not (out / "case2.csv").exists()  # refused before the run


def test_the_package_imports_without_mcap():
    code = ("import sys, forceimpedance, forceimpedance.studies.ros2_bag, forceimpedance.cli\n"
            "forceimpedance.cli.build_parser()\n"
            "print(sorted(m for m in sys.modules\n"
            "             if m.split('.')[0] in ('mcap', 'mcap_ros2')))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout  # fmt: skip
    assert out.strip() == "[]"


def test_bad_arguments_are_refused(tmp_path):
    _, res = _onedof()
    with pytest.raises(fi.ParameterError, match=r"every must be an integer >= 1 \(samples\), "
                                                r"got 0"):  # fmt: skip
        ros2_bag.write_mcap(res, tmp_path / "x.mcap", "force_impedance", every=0)
    with pytest.raises(fi.ParameterError, match=r"path must be a file, got .* \(a folder\)"):
        ros2_bag.write_mcap(res, tmp_path, "force_impedance")
    with pytest.raises(fi.ParameterError, match=r"plant must be 1dof, rcid or arm, got 'ur5'"):
        ros2_bag.write_mcap(res, tmp_path / "x.mcap", "force_impedance", plant="ur5")
    other = fi.SimulationResult({"t": np.zeros(2), "y": np.ones(2)}, {"t": "s", "y": "m"})
    with pytest.raises(fi.ParameterError, match="result must be a run of the 1-dof plant"):
        ros2_bag.write_mcap(other, tmp_path / "x.mcap", "force_impedance")
    with pytest.raises(fi.ParameterError, match="must be one of force_impedance.*got 'pid'"):
        ros2_bag.write_mcap(res, tmp_path / "x.mcap", "pid")
    assert not list(tmp_path.glob("*.mcap")) and not list(tmp_path.glob(".*tmp"))
    assert math.isfinite(res.fe.max())
