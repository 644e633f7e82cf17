"""The UR backend without a robot: the state mapping on known values (the rotation vector
checked against Rodrigues' formula written out, the wrench's sign), the getters' names
against the installed ur_rtde, the session (servoL inside initPeriod / waitPeriod) against
stand-ins of ur_rtde's interfaces, the pose-step limits, the import without ur_rtde and the
one-line error when no robot answers."""

import importlib
import math
import sys
import time
import types

import numpy as np
import pytest

from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.robots import ur
from forceimpedance.robots.protocol import H_ROBOT_ERROR, H_STATE_MISSED

AXIS = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
ANGLE = 0.7
ROTVEC = ANGLE * AXIS
POSE = [0.4, -0.2, 0.3, *ROTVEC]


def rodrigues(axis, angle):
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k @ k


VALUES = dict(
    q=[0.1, -1.2, 1.3, -1.6, -1.57, 0.2],
    dq=[0.01, 0.02, 0.03, 0.04, 0.05, 0.06],
    tcp_pose=POSE,
    tcp_speed=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
    tcp_force=[1.0, -2.0, 30.0, 0.1, -0.2, 0.3],
    timestamp=123.456,
)


def test_pose_rotation_vector_to_matrix():
    s = ur.ur_state(**VALUES)
    expected = rodrigues(AXIS, ANGLE)
    assert not np.allclose(expected, expected.T)  # a transpose would show
    np.testing.assert_allclose(s.rotation, expected, atol=1e-14)
    np.testing.assert_array_equal(s.position, [0.4, -0.2, 0.3])
    np.testing.assert_array_equal(s.sensor_position, s.position)


def test_joints_twist_time_and_no_torques():
    s = ur.ur_state(**VALUES)
    np.testing.assert_array_equal(s.q, VALUES["q"])
    np.testing.assert_array_equal(s.dq, VALUES["dq"])
    np.testing.assert_array_equal(s.twist, VALUES["tcp_speed"])
    np.testing.assert_array_equal(s.tau, np.zeros(6))
    assert s.t == 123.456 and s.health == 0


def test_wrench_is_the_negative_of_the_force_on_the_tool():
    # the table pushes the tool up (+30 N on the tool): the tool pushes the table down
    s = ur.ur_state(**VALUES)
    np.testing.assert_array_equal(s.wrench, [-1.0, 2.0, -30.0, -0.1, 0.2, -0.3])
    assert s.wrench_frame == "base_tcp" and ur.TCP_FORCE_SIGN == -1.0


def test_stops_set_the_error_bit():
    assert ur.ur_state(**VALUES, protective_stopped=True).health == H_ROBOT_ERROR
    assert ur.ur_state(**VALUES, emergency_stopped=True).health == H_ROBOT_ERROR


def test_wrong_lengths_are_one_line_errors():
    with pytest.raises(ParameterError, match=r"^tcp_pose must have 6 values, got shape \(7,\)"):
        ur.ur_state(**{**VALUES, "tcp_pose": [0.0] * 7})
    with pytest.raises(ParameterError, match=r"^q must have 6 values"):
        ur.ur_state(**{**VALUES, "q": [0.0] * 7})


class Receive:
    """A stand-in for rtde_receive.RTDEReceiveInterface."""

    def __init__(self, host="h", frequency=500.0, values=VALUES):
        self.host, self.frequency = host, frequency
        self.values = dict(values)
        self.protective = False
        self.lost = False
        self.disconnected = False

    def getActualQ(self):
        return self.values["q"]

    def getActualQd(self):
        return self.values["dq"]

    def getActualTCPPose(self):
        return self.values["tcp_pose"]

    def getActualTCPSpeed(self):
        return self.values["tcp_speed"]

    def getActualTCPForce(self):
        return self.values["tcp_force"]

    def getTimestamp(self):
        return self.values["timestamp"]

    def isProtectiveStopped(self):
        return self.protective

    def isEmergencyStopped(self):
        return False

    def isConnected(self):
        return not self.lost

    def disconnect(self):
        self.disconnected = True


def test_read_uses_getters_the_installed_ur_rtde_has():
    rtde_receive = pytest.importorskip("rtde_receive")
    rtde_control = pytest.importorskip("rtde_control")
    getters = [n for n in vars(Receive) if n.startswith(("get", "is"))]
    for name in getters + ["disconnect"]:
        assert hasattr(rtde_receive.RTDEReceiveInterface, name), name
    for name in ("servoL", "servoStop", "initPeriod", "waitPeriod", "stopScript", "disconnect"):
        assert hasattr(rtde_control.RTDEControlInterface, name), name
    s = ur.ur_read(Receive())
    np.testing.assert_allclose(s.rotation, rodrigues(AXIS, ANGLE), atol=1e-14)


# -- the session, against stand-ins of ur_rtde ------------------------------------------------
class Control:
    def __init__(self, host, frequency, log):
        self.host, self.frequency, self.log = host, frequency, log
        self.ok = True

    def initPeriod(self):
        self.log.append(("initPeriod",))
        return f"t{len(self.log)}"

    def waitPeriod(self, t_start):
        self.log.append(("waitPeriod", t_start))

    def servoL(self, pose, speed, acceleration, dt, lookahead_time, gain):
        self.log.append(("servoL", list(pose), speed, acceleration, dt, lookahead_time, gain))
        return self.ok

    def servoStop(self):
        self.log.append(("servoStop",))

    def stopScript(self):
        self.log.append(("stopScript",))

    def disconnect(self):
        self.log.append(("disconnect",))


def backend(monkeypatch, **kw):
    log = []
    made = {}

    def receive(host, frequency):
        made["receive"] = Receive(host, frequency)
        return made["receive"]

    def control(host, frequency):
        made["control"] = Control(host, frequency, log)
        return made["control"]

    mods = (types.SimpleNamespace(RTDEControlInterface=control),
            types.SimpleNamespace(RTDEReceiveInterface=receive))  # fmt: skip
    monkeypatch.setattr(ur, "_rtde", lambda: mods)
    return ur.URBackend("192.168.1.10", **kw), log, made


def command(pose, twist=(0.0,) * 6):
    return np.array([pose, twist], float)


def test_session_servoes_inside_the_period(monkeypatch):
    b, log, made = backend(monkeypatch, lookahead_time=0.05, gain=500.0)
    assert (b.command, b.period, b.n_joints) == ("cartesian_pose", 1 / 500, 6)
    s0 = b.connect()
    assert made["control"].frequency == 500.0 and made["receive"].host == "192.168.1.10"
    np.testing.assert_array_equal(s0.position, POSE[:3])
    target = [0.4 + 4e-4, -0.2, 0.3, *ROTVEC]  # 0.2 m/s for one 2 ms period
    b.write(command(target))
    t_start = log[0]
    assert t_start == ("initPeriod",)
    assert log[1] == ("servoL", target, 0.5, 0.5, 1 / 500, 0.05, 500.0)
    assert log[2] == ("waitPeriod", "t1")
    made["receive"].values["timestamp"] += 0.002
    s1 = b.read()
    assert log[3] == ("initPeriod",) and s1.health == 0
    s2 = b.read()  # no write in between: the period is waited out, the state is not new
    assert log[4] == ("waitPeriod", "t4") and log[5] == ("initPeriod",)
    assert s2.health == H_STATE_MISSED
    b.close()
    assert [e[0] for e in log[-3:]] == ["servoStop", "stopScript", "disconnect"]
    assert made["receive"].disconnected
    b.close()
    with pytest.raises(ParameterError, match="not connected: call connect"):
        b.write(command(POSE))


def test_pose_steps_beyond_the_speed_limits_are_refused(monkeypatch):
    b, log, _ = backend(monkeypatch)
    b.connect()
    far = [0.4 + 6e-4, -0.2, 0.3, *ROTVEC]  # 0.3 m/s > 0.25 m/s
    with pytest.raises(ParameterError, match=r"moves the tcp 0.0006 m in one period, more than "
                                             r"max_speed \* period = 0.0005 m") as e:  # fmt: skip
        b.write(command(far))
    assert "\n" not in str(e.value)
    turned = [*POSE[:3], *(ROTVEC + 3e-3 * AXIS)]  # 1.5 rad/s about the same axis
    with pytest.raises(ParameterError, match=r"turns the tcp 0.003 rad in one period"):
        b.write(command(turned))
    with pytest.raises(ParameterError, match=r"^command must be finite, got pose"):
        b.write(command(POSE, (0.0, float("inf"), 0.0, 0.0, 0.0, 0.0)))
    with pytest.raises(ParameterError, match=r"shape \(2, 6\), got shape \(6,\)"):
        b.write(np.array(POSE))
    assert not any(e[0] == "servoL" for e in log)
    # within the limits step by step: each step is from the last pose written
    for k in range(1, 4):
        b.write(command([0.4 + k * 4e-4, -0.2, 0.3, *(ROTVEC + k * 1.5e-3 * AXIS)]))
    assert sum(e[0] == "servoL" for e in log) == 3


def test_limits_are_parameters(monkeypatch):
    b, _, _ = backend(monkeypatch, max_speed=0.5, frequency=125.0)
    assert b.period == 1 / 125
    b.connect()
    b.write(command([0.4 + 3.9e-3, -0.2, 0.3, *ROTVEC]))  # 0.49 m/s at 125 Hz
    for kw, match in [
        ({"frequency": 1000.0}, r"^frequency must be within 1 .. 500 \[Hz\], got 1000.0"),
        ({"lookahead_time": 0.5}, r"^lookahead_time must be within 0.03 .. 0.2 \[s\]"),
        ({"gain": 50}, r"^gain must be within 100 .. 2000 \[-\], got 50.0"),
        ({"max_speed": "fast"}, r"^max_speed must be a number \[m/s\]"),
    ]:
        with pytest.raises(ParameterError, match=match):
            backend(monkeypatch, **kw)
    with pytest.raises(ParameterError, match=r"^host must be the robot's address"):
        ur.URBackend(None)


def test_a_protective_stop_or_a_refused_servo_sets_the_error_bit(monkeypatch):
    b, log, made = backend(monkeypatch)
    b.connect()
    made["receive"].protective = True
    assert b.read().health & H_ROBOT_ERROR
    made["receive"].protective = False
    made["control"].ok = False
    b.write(command(POSE))
    assert b.read().health & H_ROBOT_ERROR
    with pytest.raises(SimulationError, match="has stopped: servoL was refused"):
        b.write(command(POSE))


def test_a_lost_connection_sets_the_error_bit(monkeypatch):
    b, _, made = backend(monkeypatch)
    b.connect()
    made["receive"].lost = True
    made["receive"].values["timestamp"] += 0.002
    assert b.read().health == H_ROBOT_ERROR
    assert b.error == "the RTDE connection was lost"


def test_refused_connection_is_one_line_naming_the_host(monkeypatch):
    made = {}

    def receive(host, frequency):
        made["receive"] = Receive(host, frequency)
        return made["receive"]

    def control(host, frequency):
        raise RuntimeError("RTDE control script not running\nstart it")

    mods = (types.SimpleNamespace(RTDEControlInterface=control),
            types.SimpleNamespace(RTDEReceiveInterface=receive))  # fmt: skip
    monkeypatch.setattr(ur, "_rtde", lambda: mods)
    with pytest.raises(ParameterError) as e:
        ur.URBackend("10.0.0.7").connect()
    msg = str(e.value)
    assert "\n" not in msg and "'10.0.0.7'" in msg and "control interface" in msg
    assert made["receive"].disconnected  # the half-open session is closed


def test_no_robot_answering_fails_fast_with_one_line():
    pytest.importorskip("rtde_control")
    # 127.0.0.1: nothing listens on RTDE's port 30004, the connection is refused at once
    b = ur.URBackend("127.0.0.1")
    start = time.monotonic()
    with pytest.raises(ParameterError, match=r"^no UR answers at host '127.0.0.1'") as e:
        b.connect()
    assert time.monotonic() - start < 5.0
    assert "\n" not in str(e.value) and "30004" in str(e.value)


def test_module_imports_and_backend_names_the_extra_without_ur_rtde(monkeypatch):
    import forceimpedance.robots as robots

    monkeypatch.setitem(sys.modules, "rtde_control", None)  # import rtde_control fails
    monkeypatch.setitem(sys.modules, "rtde_receive", None)
    monkeypatch.setattr(robots, "ur", ur)  # put back after the fresh import
    monkeypatch.delitem(sys.modules, "forceimpedance.robots.ur")
    fresh = importlib.import_module("forceimpedance.robots.ur")
    np.testing.assert_array_equal(fresh.ur_state(**VALUES).position, POSE[:3])
    with pytest.raises(ParameterError, match=r"pip install 'forceimpedance\[ur\]'") as e:
        fresh.URBackend("192.168.1.10")
    assert "\n" not in str(e.value)
