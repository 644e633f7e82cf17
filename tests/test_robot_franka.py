"""The Franka backend without a robot: the state mapping on known values (pylibfranka's
RobotState has no Python constructor, so plain objects with its attribute names stand in,
and the names are checked against the installed pylibfranka), the model terms, the command
checks, the session against a stand-in of pylibfranka, the import without pylibfranka and
the one-line error when no robot answers."""

import importlib
import math
import sys
import time
import types

import numpy as np
import pytest

from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.robots import franka
from forceimpedance.robots.protocol import H_ROBOT_ERROR, H_STATE_MISSED, RobotLimits

# a rotation that is not symmetric (a row-/column-major mix-up transposes it): 30 deg about
# z, then 50 deg about the new x
C, S = math.cos(math.radians(30)), math.sin(math.radians(30))
RZ = np.array([[C, -S, 0.0], [S, C, 0.0], [0.0, 0.0, 1.0]])
CX, SX = math.cos(math.radians(50)), math.sin(math.radians(50))
RX = np.array([[1.0, 0.0, 0.0], [0.0, CX, -SX], [0.0, SX, CX]])
R = RZ @ RX
P = np.array([0.31, -0.12, 0.47])
# a zero Jacobian with distinct entries: J[i, j] = 10 i + j + 1
J = np.arange(6)[:, None] * 10.0 + np.arange(7)[None, :] + 1.0
DQ = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7])


def pose_column_major(rotation, position):
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rotation, position
    return t.flatten(order="F").tolist()


class Duration:
    def __init__(self, sec):
        self.sec = sec

    def to_sec(self):
        return self.sec


def raw_state(t=12.345, jac=None, errors=False, mode="Move", **over):
    """A stand-in for pylibfranka.RobotState with known values."""
    values = dict(
        q=[0.0, -0.3, 0.1, -1.8, 0.2, 1.5, 0.4],
        dq=DQ.tolist(),
        tau_J=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
        tau_J_d=[0.0] * 7,
        O_T_EE=pose_column_major(R, P),
        O_F_ext_hat_K=[1.5, -2.5, 3.5, 0.1, -0.2, 0.3],
        time=Duration(t),
        current_errors=errors,
        robot_mode=types.SimpleNamespace(name=mode),
    )
    if jac is not None:
        values["jac"] = np.asarray(jac, float)  # what the stand-in model's Jacobian gives
    values.update(over)
    return types.SimpleNamespace(**values)


class Model:
    """A stand-in for pylibfranka.Model: known column-major arrays."""

    def __init__(self, jacobian=J, mass=None):
        self.jacobian = np.asarray(jacobian, float)
        # not symmetric on purpose: the test is of the layout, not of physics
        self.mass_matrix = np.diag(np.arange(1.0, 8.0)) if mass is None else mass
        self.calls = {"mass": 0, "coriolis": 0}

    def zero_jacobian(self, raw):
        return getattr(raw, "jac", self.jacobian).flatten(order="F").tolist()

    def mass(self, raw):
        self.calls["mass"] += 1
        return self.mass_matrix.flatten(order="F").tolist()

    def coriolis(self, raw):
        self.calls["coriolis"] += 1
        return [0.5, -0.5, 0.25, 0.0, 0.1, -0.1, 0.05]


# -- the state mapping ---------------------------------------------------------------------
def test_pose_from_column_major_O_T_EE():
    s = franka.franka_state(raw_state(), Model())
    np.testing.assert_allclose(s.rotation, R, atol=1e-15)
    np.testing.assert_allclose(s.position, P, atol=1e-15)
    assert not np.allclose(R, R.T)  # the test would not see a transpose otherwise


def test_joints_time_and_twist():
    s = franka.franka_state(raw_state(), Model())
    np.testing.assert_array_equal(s.q, [0.0, -0.3, 0.1, -1.8, 0.2, 1.5, 0.4])
    np.testing.assert_array_equal(s.dq, DQ)
    np.testing.assert_array_equal(s.tau, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    assert s.t == 12.345
    np.testing.assert_allclose(s.twist, J @ DQ)
    # J[0] = 1..7: the first row (linear x) is sum((j+1) dq_j)
    assert s.twist[0] == pytest.approx(sum((j + 1) * DQ[j] for j in range(7)))


def test_jacobian_given_instead_of_model():
    s = franka.franka_state(raw_state(), jacobian=J)
    np.testing.assert_allclose(s.twist, J @ DQ)
    with pytest.raises(ParameterError, match="model"):
        franka.franka_state(raw_state())


def test_wrench_is_libfrankas_sign_in_the_base_frame():
    # libfranka: O_F_ext_hat_K positive = applied by the robot to the environment, our sign
    s = franka.franka_state(raw_state(), Model())
    np.testing.assert_array_equal(s.wrench, [1.5, -2.5, 3.5, 0.1, -0.2, 0.3])
    assert s.wrench_frame == "base_tcp"
    assert franka.EXT_WRENCH_SIGN == 1.0
    np.testing.assert_array_equal(s.sensor_position, s.position)


def test_health_from_errors_and_mode():
    pylibfranka = pytest.importorskip("pylibfranka")
    ok = franka.franka_state(raw_state(errors=pylibfranka.Errors()), Model())
    assert ok.health == 0  # Errors() is no error
    assert franka.franka_state(raw_state(errors=True), Model()).health == H_ROBOT_ERROR
    for mode in ("Reflex", "UserStopped", "AutomaticErrorRecovery"):
        raw = raw_state(robot_mode=getattr(pylibfranka.RobotMode, mode))
        assert franka.franka_state(raw, Model()).health == H_ROBOT_ERROR, mode
    for mode in ("Move", "Idle"):
        raw = raw_state(robot_mode=getattr(pylibfranka.RobotMode, mode))
        assert franka.franka_state(raw, Model()).health == 0, mode


def test_wrong_field_sizes_are_one_line_errors():
    with pytest.raises(ParameterError, match=r"^O_T_EE must have 16 values") as e:
        franka.franka_state(raw_state(O_T_EE=[1.0] * 12), Model())
    assert "\n" not in str(e.value)
    with pytest.raises(ParameterError, match=r"^q must have 7 values"):
        franka.franka_state(raw_state(q=[0.0] * 6), Model())


def test_the_names_read_exist_in_the_installed_pylibfranka():
    pylibfranka = pytest.importorskip("pylibfranka")
    for name in ("q", "dq", "tau_J", "tau_J_d", "O_T_EE", "O_F_ext_hat_K", "time",
                 "current_errors", "robot_mode"):  # fmt: skip
        assert hasattr(pylibfranka.RobotState, name), name
    for name in ("mass", "coriolis", "zero_jacobian"):
        assert hasattr(pylibfranka.Model, name), name
    for name in ("start_torque_control", "load_model", "stop", "set_collision_behavior"):
        assert hasattr(pylibfranka.Robot, name), name
    for name in ("readOnce", "writeOnce"):
        assert hasattr(pylibfranka.ActiveControlBase, name), name
    assert hasattr(pylibfranka.Duration, "to_sec")
    for mode in franka.STOPPED_MODES:
        assert mode in pylibfranka.RobotMode.__members__, mode
    tau = pylibfranka.Torques([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    tau.motion_finished = True
    assert list(tau.tau_J) == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    with pytest.raises(TypeError):
        pylibfranka.RobotState()  # why the tests use stand-ins


# -- the model terms -----------------------------------------------------------------------
def test_dynamics_terms_from_the_model():
    m = np.arange(49.0).reshape(7, 7) + 10 * np.eye(7)  # not symmetric: the layout shows
    model = Model(mass=m)
    raw = raw_state()
    dyn = franka.FrankaDynamics(model, raw, J, DQ)
    np.testing.assert_array_equal(dyn.jacobian(), J)
    np.testing.assert_array_equal(dyn.mass(), m)
    np.testing.assert_array_equal(dyn.bias(), [0.5, -0.5, 0.25, 0.0, 0.1, -0.1, 0.05])
    np.testing.assert_array_equal(dyn.jdot_qdot(), np.zeros(6))  # no previous state
    b = np.arange(1.0, 8.0)
    np.testing.assert_allclose(dyn.solve_mass(b), np.linalg.solve(m, b))
    rows = np.vstack([b, -2 * b, b**2])
    np.testing.assert_allclose(dyn.solve_mass(rows), np.linalg.solve(m, rows.T).T)
    assert model.calls == {"mass": 1, "coriolis": 1}  # asked once per state
    with pytest.raises(ParameterError, match=r"rhs must have shape \(7,\) or \(k, 7\)"):
        dyn.solve_mass(np.ones(6))


# -- the session, against a stand-in of pylibfranka -----------------------------------------
class FakeNetwork(RuntimeError):
    pass


class FakeControlError(RuntimeError):
    pass


class FakeLib:
    """pylibfranka's names the backend uses; the robot plays back given states."""

    NetworkException = FakeNetwork
    ControlException = FakeControlError
    CommandException = type("CommandException", (RuntimeError,), {})
    InvalidOperationException = type("InvalidOperationException", (RuntimeError,), {})
    RealtimeException = type("RealtimeException", (RuntimeError,), {})
    RealtimeConfig = types.SimpleNamespace(kEnforce="enforce", kIgnore="ignore")

    class Torques:
        def __init__(self, tau):
            assert len(tau) == 7
            self.tau_J = list(tau)
            self.motion_finished = False

    def __init__(self, states, model=None):
        lib = self
        self.states = list(states)
        self.written = []
        self.model = model or Model()

        class Control:
            def readOnce(self):
                s = lib.states.pop(0)
                if isinstance(s, Exception):
                    raise s
                return s, Duration(0.001)

            def writeOnce(self, cmd):
                lib.written.append(cmd)

        class Robot:
            def __init__(self, host, config):
                lib.host, lib.config = host, config

            def load_model(self):
                return lib.model

            def start_torque_control(self):
                return Control()

            def stop(self):
                lib.stopped = True

            def set_collision_behavior(self, *thresholds):
                lib.collision = thresholds

        self.Robot = Robot


def backend(monkeypatch, states, **kw):
    lib = FakeLib(states)
    monkeypatch.setattr(franka, "_pylibfranka", lambda: lib)
    return franka.FrankaBackend("172.16.0.2", **kw), lib


def test_session_reads_writes_and_closes(monkeypatch):
    j2 = J + 0.5 * np.eye(6, 7)
    states = [raw_state(t=1.0), raw_state(t=1.001, jac=j2)]
    b, lib = backend(monkeypatch, states, realtime=False)
    assert (b.command, b.period, b.n_joints) == ("torque", 1e-3, 7)
    s0 = b.connect()
    assert (lib.host, lib.config) == ("172.16.0.2", "ignore")
    np.testing.assert_allclose(s0.rotation, R, atol=1e-15)
    np.testing.assert_array_equal(b.dynamics().jdot_qdot(), np.zeros(6))
    b.write(np.full(7, 0.5))
    assert lib.written[-1].tau_J == [0.5] * 7
    s1 = b.read()
    assert s1.t == 1.001
    dyn = b.dynamics()
    np.testing.assert_array_equal(dyn.jacobian(), j2)
    np.testing.assert_allclose(dyn.jdot_qdot(), (j2 - J) / 0.001 @ DQ, rtol=1e-9)
    b.close()
    assert lib.written[-1].motion_finished and lib.written[-1].tau_J == [0.0] * 7
    b.close()  # twice is fine
    with pytest.raises(ParameterError, match="not connected: call connect"):
        b.read()


def test_commands_out_of_limits_are_refused(monkeypatch):
    b, lib = backend(monkeypatch, [raw_state()])
    b.connect()
    cases = [
        (np.ones(6), r"^command must be 7 joint torques \[N m\], got shape \(6,\)"),
        ([0, 0, float("nan"), 0, 0, 0, 0], r"^command must be finite, got \(0, 0, nan"),
        ([0, 0, 0, 0, 0, 0, 12.5], r"exceeds torque_max .* at joints \[7\]"),
        ([0, 1.5, 0, 0, 0, 0, 0], r"changes by .* more than torque_rate \* period .* \[2\]"),
    ]
    for cmd, match in cases:
        with pytest.raises(ParameterError, match=match) as e:
            b.write(cmd)
        assert "\n" not in str(e.value)
    assert lib.written == []
    b.write([0, 1.0, 0, 0, 0, 0, 0])  # 1 N m in 1 ms: the limit itself
    b.write([0, 2.0, 0, 0, 0, 0, 0])  # the step is from the last command
    assert lib.written[-1].tau_J[1] == 2.0


def test_tighter_limits_and_bad_parameters(monkeypatch):
    lib = FakeLib([])
    monkeypatch.setattr(franka, "_pylibfranka", lambda: lib)
    tight = RobotLimits(torque_max=(10.0,) * 7, torque_rate=(500.0,) * 7, max_missed=5)
    assert franka.FrankaBackend("h", limits=tight).limits is tight
    wide = RobotLimits(torque_max=(100.0,) * 7, torque_rate=(1000.0,) * 7)
    with pytest.raises(ParameterError, match=r"limits.torque_max must be <= the Franka's"):
        franka.FrankaBackend("h", limits=wide)
    with pytest.raises(ParameterError, match=r"^host must be the robot's address"):
        franka.FrankaBackend("")
    with pytest.raises(ParameterError, match=r"^realtime must be True or False, got 1"):
        franka.FrankaBackend("h", realtime=1)


def test_a_reflex_sets_the_error_bit_and_stops_writes(monkeypatch):
    b, lib = backend(monkeypatch, [raw_state(), FakeControlError("libfranka: cartesian_reflex")])
    s0 = b.connect()
    s = b.read()
    assert s.health & H_ROBOT_ERROR and s.health & H_STATE_MISSED
    np.testing.assert_array_equal(s.q, s0.q)
    assert "cartesian_reflex" in b.error
    with pytest.raises(SimulationError, match="has stopped: libfranka: cartesian_reflex"):
        b.write(np.zeros(7))
    b.close()  # no finishing command after an error
    assert lib.written == []


def test_network_error_is_one_line_naming_the_host(monkeypatch):
    lib = FakeLib([])

    def refuse(host, config):
        raise FakeNetwork("libfranka: Connection to FCI refused.\nPlease enable FCI.")

    lib.Robot = refuse
    monkeypatch.setattr(franka, "_pylibfranka", lambda: lib)
    with pytest.raises(ParameterError) as e:
        franka.FrankaBackend("10.0.0.9").connect()
    msg = str(e.value)
    assert "\n" not in msg and "'10.0.0.9'" in msg and "FCI" in msg and "ping 10.0.0.9" in msg


def test_no_robot_answering_fails_fast_with_one_line():
    pytest.importorskip("pylibfranka")
    # 127.0.0.1: nothing listens on libfranka's port, the connection is refused at once
    b = franka.FrankaBackend("127.0.0.1")
    start = time.monotonic()
    with pytest.raises(ParameterError, match=r"^no Franka answers at host '127.0.0.1'") as e:
        b.connect()
    assert time.monotonic() - start < 5.0
    assert "\n" not in str(e.value)


# -- without pylibfranka ----------------------------------------------------------------------
def test_module_imports_and_backend_names_the_extra_without_pylibfranka(monkeypatch):
    import forceimpedance.robots as robots

    monkeypatch.setitem(sys.modules, "pylibfranka", None)  # import pylibfranka fails
    monkeypatch.setattr(robots, "franka", franka)  # put back after the fresh import
    monkeypatch.delitem(sys.modules, "forceimpedance.robots.franka")
    fresh = importlib.import_module("forceimpedance.robots.franka")
    state = fresh.franka_state(raw_state(), Model())  # the mapping needs no pylibfranka
    np.testing.assert_allclose(state.position, P)
    with pytest.raises(ParameterError, match=r"pip install 'forceimpedance\[franka\]'") as e:
        fresh.FrankaBackend("172.16.0.2")
    assert "\n" not in str(e.value)


def test_collision_thresholds_go_to_the_robot_before_control(monkeypatch):
    lo, hi = [30.0] * 7, [40.0] * 7
    flo, fhi = [30.0] * 6, [60.0] * 6
    b, lib = backend(monkeypatch, [raw_state()], collision=(lo, hi, flo, fhi))
    b.connect()
    assert lib.collision == (lo, hi, flo, fhi)
    with pytest.raises(ParameterError, match=r"^collision must be \(lower_torque"):
        franka.FrankaBackend("h", collision=(lo, hi, flo))
    with pytest.raises(ParameterError, match=r"^collision's lower_force must be <= its upper"):
        franka.FrankaBackend("h", collision=(lo, hi, fhi, flo))
