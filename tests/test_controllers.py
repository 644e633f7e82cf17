"""Controller laws: Fig. 5 == Fig. 4, limits, state, axes, discretisation."""

import numpy as np
import pytest

import forceimpedance as fi

T = 2e-3


def random_inputs(rng, n_steps, n_axes):
    """Measurement and reference sequences exercising both integrator limits."""
    return dict(
        x=rng.normal(0.0, 2e-3, (n_steps, n_axes)),
        v=rng.normal(0.0, 2e-2, (n_steps, n_axes)),
        fe=rng.normal(40.0, 150.0, (n_steps, n_axes)),
        xd=rng.normal(1e-3, 2e-3, (n_steps, n_axes)),
        vd=rng.normal(0.0, 1e-2, (n_steps, n_axes)),
        ad=rng.normal(0.0, 1e-1, (n_steps, n_axes)),
        fd=rng.uniform(0.0, 150.0, (n_steps, n_axes)),
    )


def run(ctrl, seq):
    outs = []
    states = []
    for i in range(seq["x"].shape[0]):
        o = ctrl.step(*(seq[name][i] for name in ("x", "v", "fe", "xd", "vd", "ad", "fd")))
        outs.append(np.stack([o.acc_ref, o.x_ref, o.v_ref]).copy())
        states.append(ctrl.state_array.copy())
    return np.array(outs), np.array(states)


def test_fig5_form_equals_fig4_form(rng):
    imp = fi.paper_impedance(6)
    seq = random_inputs(rng, 500, 6)
    a, sa = run(fi.ForceImpedanceController(T, imp, imp, KF=40.0, form="fig4"), seq)
    b, sb = run(fi.ForceImpedanceController(T, imp, imp, KF=40.0, form="fig5"), seq)
    # Algebraically identical; the two expressions differ only by rounding (xD cancels).
    scale = np.max(np.abs(a[:, 0]))
    np.testing.assert_allclose(a[:, 0], b[:, 0], rtol=0, atol=1e-12 * scale)
    np.testing.assert_array_equal(a[:, 1:], b[:, 1:])
    np.testing.assert_array_equal(sa, sb)


def test_fig5_requires_equal_dynamics():
    with pytest.raises(fi.ParameterError, match="fig5"):
        fi.ForceImpedanceController(T, fi.Impedance(1, 2, 3), fi.Impedance(1, 2, 4), form="fig5")


def test_integrators_stay_on_their_side(rng):
    imp = fi.paper_impedance(3)
    _, s = run(fi.ForceImpedanceController(T, imp, KF=40.0), random_inputs(rng, 2000, 3))
    assert np.all(s["u_push"] <= 0.0) and np.all(s["u_pull"] >= 0.0)
    assert np.any(s["u_push"] < 0.0) and np.any(s["u_pull"] > 0.0)  # both were active


def test_below_the_limit_it_is_the_new_impedance_controller(rng):
    free = fi.Impedance(100.0, 2e4, 4e5)
    contact = fi.Impedance(300.0, 9e3, 1e5)
    seq = random_inputs(rng, 300, 1)
    seq["fe"] = np.abs(seq["fe"]) * 0.1  # pushing, below the limit
    seq["fd"][:] = 1e9
    fic = fi.ForceImpedanceController(T, free, contact, KF=40.0)
    a, s = run(fic, seq)
    b, _ = run(fi.NewImpedanceController(T, free, contact), seq)
    assert np.all(s["u_push"] == 0.0) and np.all(s["u_pull"] == 0.0)
    np.testing.assert_array_equal(a, b)


def test_conventional_impedance_is_eq2(rng):
    imp = fi.Impedance(200.0, 1.2e4, 1.8e5)
    c = fi.ImpedanceController(T, imp)
    x, v, fe, xd, vd, ad = rng.normal(size=6)
    o = c.step(x, v, fe, xd, vd, ad)
    expected = ad + (-fe + 1.2e4 * (vd - v) + 1.8e5 * (xd - x)) / 200.0  # eq. 2
    assert o.acc_ref[0] == pytest.approx(expected, rel=1e-14)


def test_axes_are_independent(rng):
    imp6 = fi.paper_impedance(6)
    seq = random_inputs(rng, 200, 6)
    a, _ = run(fi.ForceImpedanceController(T, imp6, KF=[10, 20, 30, 40, 50, 60]), seq)
    for i in range(6):
        imp1 = fi.Impedance(imp6.M[i], imp6.B[i], imp6.K[i])
        one = {n: s[:, i : i + 1] for n, s in seq.items()}
        b, _ = run(fi.ForceImpedanceController(T, imp1, KF=10.0 * (i + 1)), one)
        np.testing.assert_array_equal(a[:, :, i], b[:, :, 0])


def test_state_inspect_and_reset():
    c = fi.ForceImpedanceController(T, fi.paper_impedance(2), KF=40.0)
    c.step([0, 0], [0, 0], [500.0, 0.0], [0, 0], fd=[100.0, 100.0])
    st = c.state
    assert st.u_push[0] < 0.0 and st.u_push[1] == 0.0
    assert st.x_delta[0] < 0.0  # pushed back by the force
    c.reset()
    assert all(np.all(c.state_array[f] == 0.0) for f in c.state_array.dtype.names)
    c.reset(u_push=-1e-3, x_delta=[1e-4, 2e-4])
    assert c.state.u_push.tolist() == [-1e-3, -1e-3]
    with pytest.raises(fi.ParameterError, match="u_push"):
        c.reset(u_push=1e-3)
    with pytest.raises(fi.ParameterError, match="u_pull"):
        c.reset(u_pull=-1e-3)


def test_compliant_references():
    imp = fi.paper_impedance(1)
    c = fi.ForceImpedanceController(T, imp, KF=40.0)
    c.reset(x_delta=-2e-4, v_delta=1e-3, u_push=-1e-3)
    o = c.step(0.0, 0.0, 0.0, 5e-3, 2e-3, 0.0, 100.0)
    assert o.x_ref[0] == pytest.approx(5e-3 - 2e-4 - 1e-3)
    assert o.v_ref[0] == pytest.approx(2e-3 + 1e-3)


def test_admittance_discretisation_is_exact():
    # Constant force held: the ZOH update must equal the analytic step response of 1/B(s).
    from scipy.signal import lti, step

    contact = fi.Impedance(200.0, 1.2e4, 1.8e5)
    c = fi.NewImpedanceController(T, contact, contact)
    n = 100
    xs = []
    for _ in range(n):
        c.step(0.0, 0.0, 50.0, 0.0)
        xs.append(c.state.x_delta[0])
    t = np.arange(n + 1) * T
    _, y = step(lti([-50.0], [200.0, 1.2e4, 1.8e5]), T=t)
    np.testing.assert_allclose(xs, y[1:], rtol=1e-9, atol=1e-15)


def test_linear_maps_read_off_the_kernel_match_the_equations():
    from forceimpedance.controllers.linear import linear_maps

    free = fi.Impedance(100.0, 8e3, 2.5e5)
    contact = fi.Impedance(200.0, 1.2e4, 1.8e5)
    c = fi.ForceImpedanceController(T, free, contact, KF=30.0)
    a, b, cm, d = linear_maps(c.params)
    mx, bx, kx, mf, bf, kf = 100.0, 8e3, 2.5e5, 200.0, 1.2e4, 1.8e5
    acc_s = cm[0]  # d acc / d [x_delta, v_delta, u]
    acc_w = d[0]  # d acc / d [x, v, fe, xd, vd, ad, fd]
    np.testing.assert_allclose(acc_s, [kx / mx - kf / mf, bx / mx - bf / mf, kx / mx], rtol=1e-9)
    np.testing.assert_allclose(acc_w, [-kx / mx, -bx / mx, -1 / mf, kx / mx, bx / mx, 1.0, 0.0],
                               rtol=1e-9, atol=1e-12)  # fmt: skip
    g = T * 30.0 / kf  # eq. 8: u+ = u + T KF/Kf (fd - fe)
    np.testing.assert_allclose(b[2], [0, 0, -g, 0, 0, 0, g], rtol=1e-6, atol=1e-15)
    assert a[2, 2] == 1.0


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("field", ["x", "v", "fe", "xd", "vd", "ad"])
def test_invalid_input_holds_the_last_command_and_recovers(rng, field, bad):
    imp = fi.paper_impedance(3)
    seq = random_inputs(rng, 40, 3)
    names = ("x", "v", "fe", "xd", "vd", "ad", "fd")
    hit = fi.ForceImpedanceController(T, imp, KF=40.0)
    twin = fi.ForceImpedanceController(T, imp, KF=40.0)  # never sees the bad sample
    for i in range(40):
        args = [seq[n][i].copy() for n in names]
        if i == 20:
            before = np.stack([hit.output.acc_ref, hit.output.x_ref, hit.output.v_ref]).copy()
            state = hit.state_array.copy()
            args[names.index(field)][1] = bad  # axis 1 only
            o = hit.step(*args)
            assert o.fault.tolist() == [0.0, 1.0, 0.0]
            assert np.all(np.isfinite(o.acc_ref))
            np.testing.assert_array_equal(o.acc_ref[1], before[0, 1])  # held
            # the law's state is not advanced; the age of the last valid data counts up
            for name in hit.state_array.dtype.names:
                if name != "age":
                    assert hit.state_array[1][name] == state[1][name]
            assert hit.state_array[1]["age"] == 1.0
            continue
        o = hit.step(*args)
        if i > 20:
            assert not o.fault.any()
        if i < 20:
            twin.step(*args)
        elif i > 20:
            t = twin.step(*args)
            # the faulty sample is skipped on axis 1: it goes on as the twin that never saw it
            np.testing.assert_array_equal(o.acc_ref[1], t.acc_ref[1])


def test_negative_force_limit_is_refused_by_step_and_a_fault_in_the_kernel():
    """A negative fd is a caller's mistake: ``step`` (the friendly call) refuses it with a
    one-line error naming fd, the value and what is allowed (it was only a fault bit), and
    leaves the state alone; the real-time stepper (the compiled guard) still reports it as
    an invalid input, F_INVALID, as it does a NaN, which ``step`` also leaves to it."""
    c = fi.ForceImpedanceController(T, fi.paper_impedance(2), KF=40.0)
    before = c.state_array.copy()
    with pytest.raises(fi.ParameterError) as e:
        c.step([0, 0], [0, 0], [10.0, 10.0], [0, 0], fd=[-1.0, 50.0])
    assert str(e.value) == ("fd must be >= 0 N on every axis (the force limit; inf: no "
                            "limit), got [-1.0, 50.0]")  # fmt: skip
    assert "\n" not in str(e.value)
    assert np.array_equal(c.state_array, before)
    with pytest.raises(fi.ParameterError, match=r"fd must be >= 0 N .* got \[-2\.0, -2\.0\]"):
        c.step(0.0, 0.0, 10.0, 0.0, fd=-2.0)
    o = c.step([0, 0], [0, 0], [10.0, 10.0], [0, 0], fd=[np.nan, 50.0])  # NaN: the guard's
    assert o.fault.tolist() == [1.0, 0.0]
    o = c.step([0, 0], [0, 0], [10.0, 10.0], [0, 0], fd=[np.inf, 50.0])  # inf: no limit
    assert o.fault.tolist() == [0.0, 0.0]
    arrays = [np.zeros(2) for _ in range(8)]
    arrays[2][:] = 10.0
    arrays[6][:] = (-1.0, np.nan)
    stepper = c.realtime_step(*arrays)
    stepper()
    assert c.output.fault.tolist() == [1.0, 1.0]  # the kernel: invalid input, no exception


def test_step_without_fd_does_not_limit_the_force():
    """``step`` without fd is fd = +inf for a limiting law (documented: no cap at all),
    the same as passing inf; for the baselines (setpoint) it is a desired force of 0."""
    args = ([0.0], [0.0], [500.0], [1e-3])
    a = fi.ForceImpedanceController(T, fi.paper_impedance(1), KF=40.0)
    b = fi.ForceImpedanceController(T, fi.paper_impedance(1), KF=40.0)
    for _ in range(20):
        oa, ob = a.step(*args), b.step(*args, fd=np.inf)
        np.testing.assert_array_equal(oa.acc_ref, ob.acc_ref)
    assert a.state.u_push[0] == 0.0  # 500 N measured and no limit: the force loop idle
    doc = fi.ForceImpedanceController.step.__doc__
    assert "no force limit at all" in doc


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"fe": None}, "fe must be given"),
        ({"x": None}, "x must be given"),
        ({"x": [0.0, 0.0]}, r"x must be a number or 3 numbers \(one per axis\), got \(2,\)"),
        ({"xd": "abc"}, "xd must be a number or 3 numbers"),
        ({"health": [np.nan, 0.0, 0.0]}, "health must hold integer bit words 0..63"),
        ({"health": -1}, "health must hold integer bit words"),
        ({"health": 64}, "health must hold integer bit words"),
        ({"health": 2.5}, "health must hold integer bit words"),
    ],
)
def test_step_rejects_missing_or_misshapen_inputs_by_name(kw, message):
    # a missing force is not 0 N, a wrong health word is not "healthy"
    c = fi.ForceImpedanceController(T, fi.paper_impedance(3), KF=40.0)
    args = {"x": 0.0, "v": 0.0, "fe": 10.0, "xd": 0.0, **kw}
    with pytest.raises(fi.ParameterError, match=message):
        c.step(**args)
    assert np.all(c.state_array["age"] == 0.0)  # nothing stepped
