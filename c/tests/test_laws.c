/*
 * ctest: analytic checks of the C99 core (no Python): the paper's law settles at the force
 * limit against a stiff surface, the closed-form ZOH of a critically damped admittance,
 * single steps worked out by hand, the guard's fault bits, the safe stop, invalid inputs
 * holding the outputs, the init checks; the adaptive law: free space is the paper's law bit
 * for bit, the estimate of an elastic surface, its prior out of contact, its init checks.
 */
#include <math.h>
#include <stdio.h>

#include "forceimpedance/forceimpedance.h"

static int failures = 0;

#define CHECK(cond)                                                                        \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);      \
            ++failures;                                                                    \
        }                                                                                  \
    } while (0)

/* |a - b| <= tol (|b| + tiny) */
static int close_rel(double a, double b, double tol)
{
    return fabs(a - b) <= tol * (fabs(b) + 1e-300);
}

static const fic_mbk PAPER = {200.0, 1.2e4, 1.8e5}; /* the paper's translational axis */
static const double T = 2e-3;                       /* 500 Hz */

/* The closed-form ZOH of Mf xD'' + Bf xD' + Kf xD = -fe, critically damped (w = 30 rad/s). */
static void test_zoh_closed_form(void)
{
    double c[6];
    double w = 30.0, e = exp(-w * T);
    fic_zoh(T, PAPER.M, PAPER.B, PAPER.K, c);
    CHECK(close_rel(c[0], e * (1.0 + w * T), 1e-13));
    CHECK(close_rel(c[1], e * T, 1e-13));
    CHECK(close_rel(c[2], -e * w * w * T, 1e-13));
    CHECK(close_rel(c[3], e * (1.0 - w * T), 1e-13));
    CHECK(close_rel(c[4], -(1.0 - e * (1.0 + w * T)) / PAPER.K, 1e-12));
    CHECK(close_rel(c[5], -e * T / PAPER.M, 1e-13));
    /* undamped limit of a tiny B: cos and sin */
    fic_zoh(1e-3, 1.0, 1e-12, 1e4, c); /* w = 100 rad/s, wT = 0.1 */
    CHECK(fabs(c[0] - cos(0.1)) < 1e-14);
    CHECK(fabs(c[1] - sin(0.1) / 100.0) < 1e-16);
    CHECK(fabs(c[2] + 100.0 * sin(0.1)) < 1e-11);
}

/* The Python docstrings' examples, by hand. */
static void test_single_steps(void)
{
    fic_force_impedance_params p;
    fic_force_impedance_state s;
    fic_impedance_params pi;
    fic_impedance_state si;
    fic_force_pi_params pb;
    fic_force_pi_state sb;
    fic_input in;
    fic_output out;
    double kf = 40.0, kp1 = 1.0, kp0 = 0.0, ki = 40.0;
    unsigned f;

    CHECK(fic_force_impedance_init(&p, 1, T, &PAPER, &PAPER, &kf, NULL, 5) == FIC_OK);
    CHECK(p.axis[0].alpha == 0.25);
    CHECK(close_rel(p.axis[0].gi, T * 40.0 / 1.8e5, 1e-15));
    fic_force_impedance_reset(&s);
    fic_output_init(&out);
    fic_input_init(&in);
    in.fe[0] = 150.0;
    in.xd[0] = 1e-3;
    in.fd[0] = 100.0;
    f = fic_force_impedance_step(&p, &s, &in, &out);
    CHECK(f == 0u && out.fault[0] == 0u);
    /* Kx (xd - x) / Mx - fe / Mf */
    CHECK(close_rel(out.acc_ref[0], 0.9 - 0.75, 1e-12));
    /* u_push = -(T KF / Kf) (fe - fd); u_pull stays clamped at 0 */
    CHECK(close_rel(s.axis[0].u_push, -(T * 40.0 / 1.8e5) * 50.0, 1e-12));
    CHECK(s.axis[0].u_pull == 0.0);
    CHECK(out.x_ref[0] == 1e-3 && out.v_ref[0] == 0.0);

    /* the new impedance structure: free-space Kx (xd - x) / Mx */
    CHECK(fic_force_impedance_init(&p, 1, T, &PAPER, &PAPER, NULL, NULL, 5) == FIC_OK);
    CHECK(p.axis[0].gi == 0.0 && p.axis[0].alpha == 0.0);
    fic_force_impedance_reset(&s);
    fic_input_init(&in);
    in.xd[0] = 1e-3;
    fic_force_impedance_step(&p, &s, &in, &out);
    CHECK(close_rel(out.acc_ref[0], 0.9, 1e-12));

    /* conventional impedance */
    CHECK(fic_impedance_init(&pi, 1, T, &PAPER, NULL, NULL, 5) == FIC_OK);
    fic_impedance_reset(&si);
    fic_impedance_step(&pi, &si, &in, &out);
    CHECK(close_rel(out.acc_ref[0], 0.9, 1e-12));

    /* hybrid: position control in free space, force control once |fe| >= f_on */
    CHECK(fic_hybrid_init(&pb, 1, T, &PAPER, &kp1, &ki, NULL, NULL, 5) == FIC_OK);
    fic_hybrid_reset(&sb);
    fic_input_init(&in);
    in.xd[0] = 1e-3;
    in.fd[0] = 50.0;
    fic_hybrid_step(&pb, &sb, &in, &out);
    CHECK(close_rel(out.acc_ref[0], 0.9, 1e-12) && sb.axis[0].engaged == 0.0);
    in.fe[0] = 10.0;
    fic_hybrid_step(&pb, &sb, &in, &out);
    CHECK(close_rel(out.acc_ref[0], 40.0 / 200.0, 1e-12) && sb.axis[0].engaged == 1.0);
    CHECK(close_rel(sb.axis[0].force_integral, T * 40.0 * 40.0, 1e-12));
    in.fe[0] = 0.5; /* below f_off: released, the integral zero */
    fic_hybrid_step(&pb, &sb, &in, &out);
    CHECK(sb.axis[0].engaged == 0.0 && sb.axis[0].force_integral == 0.0);

    /* parallel: [K (xd - x) + kp (fd - fe)] / M */
    CHECK(fic_parallel_init(&pb, 1, T, &PAPER, &kp1, &ki, NULL, NULL, 5) == FIC_OK);
    fic_parallel_reset(&sb);
    in.fe[0] = 10.0;
    fic_parallel_step(&pb, &sb, &in, &out);
    CHECK(close_rel(out.acc_ref[0], (180.0 + 40.0) / 200.0, 1e-12));

    /* force tracking: [-fe + K (xd - x)] / M with rho = 0 at the engagement */
    CHECK(fic_force_tracking_init(&pb, 1, T, &PAPER, &kp0, &ki, NULL, NULL, 5) == FIC_OK);
    fic_force_tracking_reset(&sb);
    fic_force_tracking_step(&pb, &sb, &in, &out);
    CHECK(close_rel(out.acc_ref[0], (-10.0 + 180.0) / 200.0, 1e-12));
}

/*
 * The paper's law on one axis against a spring surface at x = 0 (Ke = 2e6 N/m), an ideal
 * inner loop (x'' = acc_ref, held over the period, integrated exactly). The plan presses
 * 2 mm into the surface (about 330 N), the limit is 100 N: the push integrator settles the
 * force at fd (eq. 8: u_push stops moving only when fe = fd). Then the plan withdraws 2 mm
 * above the surface and the tool settles in free space at xd.
 */
static void test_paper_law_settles_at_the_limit(void)
{
    const double ke = 2e6, fd = 100.0, kf = 40.0;
    fic_force_impedance_params p;
    fic_force_impedance_state s;
    fic_input in;
    fic_output out;
    double x = -1e-3, v = 0.0;
    int k;
    CHECK(fic_force_impedance_init(&p, 1, T, &PAPER, &PAPER, &kf, NULL, 5) == FIC_OK);
    fic_force_impedance_reset(&s);
    fic_output_init(&out);
    fic_input_init(&in);
    for (k = 0; k < 10000; ++k) { /* 20 s */
        double a;
        in.x[0] = x;
        in.v[0] = v;
        in.fe[0] = x > 0.0 ? ke * x : 0.0;
        in.xd[0] = 2e-3;
        in.fd[0] = fd;
        CHECK(fic_force_impedance_step(&p, &s, &in, &out) == 0u);
        a = out.acc_ref[0];
        x += v * T + 0.5 * a * T * T;
        v += a * T;
    }
    CHECK(fabs(ke * x - fd) < 1e-6 * fd);
    CHECK(fabs(v) < 1e-9);
    CHECK(s.axis[0].u_push < 0.0 && s.axis[0].u_pull == 0.0);
    /* the admittance's steady state: xD = -fe / Kf */
    CHECK(close_rel(s.axis[0].x_delta, -fd / PAPER.K, 1e-6));
    for (k = 0; k < 10000; ++k) { /* withdraw: free space */
        double a;
        in.x[0] = x;
        in.v[0] = v;
        in.fe[0] = x > 0.0 ? ke * x : 0.0;
        in.xd[0] = -2e-3;
        fic_force_impedance_step(&p, &s, &in, &out);
        a = out.acc_ref[0];
        x += v * T + 0.5 * a * T * T;
        v += a * T;
    }
    CHECK(fabs(x + 2e-3) < 1e-9);
    CHECK(s.axis[0].u_push == 0.0 && s.axis[0].u_pull == 0.0); /* the integrator let go */
}

/* Stale data: max_age periods ridden through on the last sample, then the safe stop. */
static void test_safe_stop(void)
{
    const double kf = 40.0;
    fic_force_impedance_params p;
    fic_force_impedance_state s;
    fic_input in;
    fic_output out;
    double x_ref_held;
    int k;
    CHECK(fic_force_impedance_init(&p, 2, T, (const fic_mbk[]){PAPER, PAPER},
                                   (const fic_mbk[]){PAPER, PAPER}, (const double[]){kf, kf},
                                   NULL, 3) == FIC_OK);
    fic_force_impedance_reset(&s);
    fic_output_init(&out);
    fic_input_init(&in);
    in.xd[0] = in.xd[1] = 1e-3;
    in.v[0] = in.v[1] = 0.01;
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == 0u);
    in.health[0] = FIC_F_STALE;
    for (k = 1; k <= 3; ++k) {
        CHECK(fic_force_impedance_step(&p, &s, &in, &out) == FIC_F_STALE);
        CHECK(out.fault[0] == FIC_F_STALE && out.fault[1] == 0u);
        CHECK(s.axis[0].head.age == (double)k && s.axis[1].head.age == 0.0);
    }
    x_ref_held = out.x_ref[0];
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == (FIC_F_STALE | FIC_F_DROPOUT));
    CHECK(out.fault[0] == (FIC_F_STALE | FIC_F_DROPOUT));
    CHECK(out.acc_ref[0] == -PAPER.B / PAPER.M * 0.01); /* brake: -(Bx/Mx) v */
    CHECK(out.v_ref[0] == 0.0 && out.x_ref[0] == x_ref_held);
    /* valid fresh data: the law runs again */
    in.health[0] = 0u;
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == 0u);
    CHECK(s.axis[0].head.age == 0.0);
}

/* Invalid inputs hold the outputs and the state; overflow counts as invalid. */
static void test_invalid_inputs_hold(void)
{
    fic_force_impedance_params p;
    fic_force_impedance_state s, before;
    fic_input in;
    fic_output out, held;
    const double kf = 40.0;
    int k;
    CHECK(fic_force_impedance_init(&p, 1, T, &PAPER, &PAPER, &kf, NULL, 2) == FIC_OK);
    fic_force_impedance_reset(&s);
    fic_output_init(&out);
    fic_input_init(&in);
    in.xd[0] = 1e-3;
    in.fe[0] = 20.0;
    in.fd[0] = 10.0;
    fic_force_impedance_step(&p, &s, &in, &out);
    held = out;
    before = s;
    in.x[0] = NAN;
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == FIC_F_INVALID);
    CHECK(out.acc_ref[0] == held.acc_ref[0] && out.x_ref[0] == held.x_ref[0] &&
          out.v_ref[0] == held.v_ref[0]);
    CHECK(s.axis[0].x_delta == before.axis[0].x_delta &&
          s.axis[0].u_push == before.axis[0].u_push && s.axis[0].head.age == 1.0);
    in.x[0] = 0.0;
    in.fd[0] = -1.0; /* a negative limit is invalid too */
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == FIC_F_INVALID);
    in.fd[0] = NAN;
    in.v[0] = NAN; /* the third invalid period: safe stop; its brake is not finite: 0 */
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == (FIC_F_INVALID | FIC_F_DROPOUT));
    CHECK(out.acc_ref[0] == 0.0 && out.v_ref[0] == 0.0 && out.x_ref[0] == held.x_ref[0]);
    /* finite inputs the law overflows on: F_INVALID, outputs held, state not advanced */
    fic_force_impedance_reset(&s);
    fic_input_init(&in);
    in.fd[0] = 10.0;
    fic_force_impedance_step(&p, &s, &in, &out);
    held = out;
    in.x[0] = -1.7e308;
    in.xd[0] = 1.7e308;
    for (k = 1; k <= 2; ++k) {
        CHECK(fic_force_impedance_step(&p, &s, &in, &out) == FIC_F_INVALID);
        CHECK(out.acc_ref[0] == held.acc_ref[0] && s.axis[0].head.age == (double)k);
    }
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == (FIC_F_INVALID | FIC_F_DROPOUT));
}

/* The health bits: force saturation reported, actuator saturation freezes the integrators,
 * unread bits and words of 64 and more ignored. */
static void test_health_bits(void)
{
    fic_force_impedance_params p;
    fic_force_impedance_state s;
    fic_force_pi_params pb;
    fic_force_pi_state sb;
    fic_input in;
    fic_output out;
    const double kf = 40.0, kp = 1.0, ki = 40.0;
    double up;
    CHECK(fic_force_impedance_init(&p, 1, T, &PAPER, &PAPER, &kf, NULL, 5) == FIC_OK);
    fic_force_impedance_reset(&s);
    fic_output_init(&out);
    fic_input_init(&in);
    in.fe[0] = 150.0;
    in.fd[0] = 100.0;
    in.health[0] = FIC_F_FORCE_SAT;
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == FIC_F_FORCE_SAT);
    up = s.axis[0].u_push;
    CHECK(up < 0.0);
    in.health[0] = FIC_F_ACT_SAT;
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == FIC_F_ACT_SAT);
    CHECK(s.axis[0].u_push == up); /* frozen */
    in.health[0] = FIC_F_INVALID | FIC_F_DROPOUT | 32u; /* not health bits: ignored */
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == 0u);
    CHECK(s.axis[0].u_push < up);
    in.health[0] = 64u + FIC_F_STALE; /* out of range: read as 0 */
    CHECK(fic_force_impedance_step(&p, &s, &in, &out) == 0u && s.axis[0].head.age == 0.0);
    /* a baseline's integral holds while an actuator saturates */
    CHECK(fic_parallel_init(&pb, 1, T, &PAPER, &kp, &ki, NULL, NULL, 5) == FIC_OK);
    fic_parallel_reset(&sb);
    fic_input_init(&in);
    in.fe[0] = 10.0;
    in.fd[0] = 30.0;
    fic_parallel_step(&pb, &sb, &in, &out);
    up = sb.axis[0].force_integral;
    CHECK(close_rel(up, T * 40.0 * 20.0, 1e-12));
    in.health[0] = FIC_F_ACT_SAT;
    CHECK(fic_parallel_step(&pb, &sb, &in, &out) == FIC_F_ACT_SAT);
    CHECK(sb.axis[0].force_integral == up);
}

static void test_init_checks(void)
{
    fic_force_impedance_params p;
    fic_force_pi_params pb;
    const fic_mbk six[6] = {PAPER, PAPER, PAPER, {1.0, 40.0, 400.0}, {1.0, 40.0, 400.0},
                            {1.0, 40.0, 400.0}};
    const fic_mbk soft = {200.0, 1.2e4, 0.0}, heavy_rot = {2e4, 40.0, 400.0};
    const double kf = 40.0, neg = -1.0, big = 2e9, zero = 0.0;
    const fic_contact_switch bad_switch = {1.0, 5.0, 1e-3};
    CHECK(fic_force_impedance_init(&p, 6, T, six, six, NULL, NULL, 5) == FIC_OK);
    CHECK(fic_force_impedance_init(&p, 0, T, six, six, NULL, NULL, 5) == FIC_E_AXES);
    CHECK(fic_force_impedance_init(&p, 7, T, six, six, NULL, NULL, 5) == FIC_E_AXES);
    CHECK(fic_force_impedance_init(&p, 1, 2.0, six, six, NULL, NULL, 5) == FIC_E_PERIOD);
    CHECK(fic_force_impedance_init(&p, 1, NAN, six, six, NULL, NULL, 5) == FIC_E_PERIOD);
    CHECK(fic_force_impedance_init(&p, 1, T, six, six, NULL, NULL, -1) == FIC_E_MAX_AGE);
    CHECK(fic_force_impedance_init(&p, 1, T, six, six, &neg, NULL, 5) == FIC_E_GAIN);
    CHECK(fic_force_impedance_init(&p, 1, T, six, six, &big, NULL, 5) == FIC_E_GAIN);
    CHECK(fic_force_impedance_init(&p, 1, T, six, six, &kf, &neg, 5) == FIC_E_GAIN);
    /* a force loop needs a stiffness; without one an admittance axis is fine */
    CHECK(fic_force_impedance_init(&p, 1, T, &soft, six, &kf, NULL, 5) == FIC_E_GAIN);
    CHECK(fic_force_impedance_init(&p, 1, T, six, &soft, &kf, NULL, 5) == FIC_E_GAIN);
    CHECK(fic_force_impedance_init(&p, 1, T, &soft, &soft, &zero, NULL, 5) == FIC_OK);
    /* 2e4 kg m^2 is beyond a rotational axis's range, not a translational one's */
    CHECK(fic_force_impedance_init(&p, 1, T, &heavy_rot, &heavy_rot, NULL, NULL, 5) == FIC_OK);
    CHECK(fic_force_impedance_init(&p, 4, T, (const fic_mbk[]){PAPER, PAPER, PAPER, heavy_rot},
                                   six, NULL, NULL, 5) == FIC_E_GAIN);
    CHECK(fic_force_impedance_init(&p, 1, T, NULL, six, NULL, NULL, 5) == FIC_E_NULL);
    CHECK(fic_hybrid_init(&pb, 1, T, six, &kf, &kf, NULL, &bad_switch, 5) == FIC_E_GAIN);
    CHECK(fic_hybrid_init(&pb, 1, T, six, &neg, &kf, NULL, NULL, 5) == FIC_E_GAIN);
    CHECK(fic_hybrid_init(&pb, 1, T, six, &kf, &kf, (const int[]){2}, NULL, 5) == FIC_E_GAIN);
    CHECK(fic_hybrid_init(&pb, 1, T, six, &kf, &kf, (const int[]){0}, NULL, 5) == FIC_OK);
    CHECK(pb.axis[0].force_axis == 0.0 && pb.axis[0].f_on == 5.0 && pb.axis[0].f_off == 1.0);
    CHECK(pb.axis[0].ki_T == T * 40.0);
}

/* The adaptive law in free space (fe = 0): the paper's law bit for bit (its record's gain at
 * the prior), the estimate at its prior throughout; with a force within the noise band
 * (|fe| <= 4 noise) still the prior. */
static void test_adaptive_free_space(void)
{
    fic_force_impedance_adaptive_params pa;
    fic_force_impedance_adaptive_state sa;
    fic_force_impedance_params pp;
    fic_force_impedance_state sp;
    fic_stiffness_adaptation ad;
    fic_input in;
    fic_output oa, op;
    double kf;
    int k, same = 1, prior = 1;
    fic_stiffness_adaptation_init(&ad);
    kf = ad.bandwidth * (1.0 + PAPER.K / ad.ke_max) / (1.0 + ad.ke_max / ad.slow_from);
    CHECK(fic_force_impedance_adaptive_init(&pa, 1, T, &PAPER, NULL, NULL, NULL, 5) == FIC_OK);
    CHECK(fic_force_impedance_init(&pp, 1, T, &PAPER, &PAPER, &kf, NULL, 5) == FIC_OK);
    CHECK(pa.axis[0].gi == pp.axis[0].gi && pa.axis[0].noise == FIC_DEFAULT_FORCE_NOISE);
    CHECK(pa.axis[0].hp == -expm1(-T / 0.05) && pa.axis[0].forget == exp(-T / 0.1));
    fic_force_impedance_adaptive_reset(&sa);
    fic_force_impedance_reset(&sp);
    fic_output_init(&oa);
    fic_output_init(&op);
    fic_input_init(&in);
    for (k = 0; k < 3000; ++k) {
        const fic_force_impedance_adaptive_axis_state *a = &sa.axis[0];
        double t = k * T;
        in.x[0] = 1e-3 * sin(3.0 * t);
        in.v[0] = 3e-3 * cos(3.0 * t);
        in.xd[0] = 2e-3 * sin(1.3 * t);
        in.vd[0] = 2.6e-3 * cos(1.3 * t);
        in.ad[0] = -3.38e-3 * sin(1.3 * t);
        in.fd[0] = k < 1500 ? 50.0 : 20.0 + 1e-3 * k;
        in.health[0] = (k % 97 == 5) ? FIC_F_ACT_SAT : 0u;
        in.fe[0] = k < 2000 ? 0.0 : 0.4 * sin(0.7 * k); /* then within the band, 4 noise */
        CHECK(fic_force_impedance_adaptive_step(&pa, &sa, &in, &oa) == in.health[0]);
        fic_force_impedance_step(&pp, &sp, &in, &op);
        if (k < 2000) {
            same &= oa.acc_ref[0] == op.acc_ref[0] && oa.x_ref[0] == op.x_ref[0] &&
                    oa.v_ref[0] == op.v_ref[0] && a->x_delta == sp.axis[0].x_delta &&
                    a->u_push == 0.0 && a->u_pull == 0.0 && sp.axis[0].u_push == 0.0;
        } else {
            same &= close_rel(oa.acc_ref[0], op.acc_ref[0], 1e-9);
        }
        prior &= a->ke_hat == ad.ke_max && a->c_hat == 1.0 / ad.ke_max &&
                 a->p_c == 1.0 / ((3.0 * 0.1) * (3.0 * 0.1)) && a->n_eff == 0.0 && a->r_var == 0.0 &&
                 a->in_contact == 0.0;
    }
    CHECK(same);
    CHECK(prior);
}

/* Loading an elastic surface (noise-free, no limit): the compliance estimate is the
 * surface's, the scheduled stiffness its upper bound close above it; the damping grows
 * as sqrt(Ke / damping_from); contact lost, the estimate is back at its prior. */
static void test_adaptive_estimate(void)
{
    const double ke = 2e5;
    fic_force_impedance_adaptive_params p;
    fic_force_impedance_adaptive_state s;
    fic_input in;
    fic_output out;
    int k, accepted = 0;
    double ne = 0.0;
    CHECK(fic_force_impedance_adaptive_init(&p, 1, T, &PAPER, NULL, NULL, NULL, 5) == FIC_OK);
    fic_force_impedance_adaptive_reset(&s);
    fic_output_init(&out);
    fic_input_init(&in); /* fd = inf: no limit */
    for (k = 0; k < 1500; ++k) {
        /* from 0.1 mm off the surface to 0.5 mm into it (100 N) in 0.8 s, then held */
        double x = k < 400 ? -1e-4 + 6e-4 * k / 400.0 : 5e-4;
        in.x[0] = x;
        in.fe[0] = x > 0.0 ? ke * x : 0.0;
        in.xd[0] = x;
        CHECK(fic_force_impedance_adaptive_step(&p, &s, &in, &out) == 0u);
        accepted += s.axis[0].n_eff != ne;
        ne = s.axis[0].n_eff;
    }
    CHECK(accepted > 100);
    CHECK(s.axis[0].in_contact == 1.0);
    CHECK(close_rel(s.axis[0].c_hat, 1.0 / ke, 1e-6)); /* measured 3e-8 */
    CHECK(s.axis[0].ke_hat >= ke && s.axis[0].ke_hat < 1.01 * ke);
    for (k = 0; k < 10; ++k) { /* contact lost */
        in.x[0] = -1e-4;
        in.fe[0] = 0.0;
        fic_force_impedance_adaptive_step(&p, &s, &in, &out);
    }
    CHECK(s.axis[0].ke_hat == p.axis[0].ke_max && s.axis[0].c_hat == 1.0 / p.axis[0].ke_max);
    CHECK(s.axis[0].in_contact == 0.0 && s.axis[0].n_eff == 0.0);
}

/* The adaptive law's init refuses what StiffnessAdaptation and the constructor refuse. */
static void test_adaptive_init_checks(void)
{
    fic_force_impedance_adaptive_params p;
    fic_stiffness_adaptation a;
    const fic_mbk soft = {200.0, 1.2e4, 0.0}, steel = {200.0, 1.2e4, 1e12};
    fic_stiffness_adaptation_init(&a);
    CHECK(fic_force_impedance_adaptive_init(&p, 1, T, &PAPER, &PAPER, &a, NULL, 5) == FIC_OK);
    CHECK(fic_force_impedance_adaptive_init(NULL, 1, T, &PAPER, NULL, &a, NULL, 5) == FIC_E_NULL);
    CHECK(fic_force_impedance_adaptive_init(&p, 7, T, &PAPER, NULL, &a, NULL, 5) == FIC_E_AXES);
    CHECK(fic_force_impedance_adaptive_init(&p, 1, T, &soft, NULL, &a, NULL, 5) == FIC_E_GAIN);
    a.ke_min = a.ke_max;
    CHECK(fic_force_impedance_adaptive_init(&p, 1, T, &PAPER, NULL, &a, NULL, 5) == FIC_E_GAIN);
    fic_stiffness_adaptation_init(&a);
    a.force_noise = 1e-12;
    CHECK(fic_force_impedance_adaptive_init(&p, 1, T, &PAPER, NULL, &a, NULL, 5) == FIC_E_GAIN);
    fic_stiffness_adaptation_init(&a);
    a.ke_min = 1.0;
    a.ke_max = 2.0; /* the gain at the prior on steel: beyond 1e9 1/s */
    CHECK(fic_force_impedance_adaptive_init(&p, 1, T, &steel, NULL, &a, NULL, 5) == FIC_E_GAIN);
}

int main(void)
{
    test_zoh_closed_form();
    test_single_steps();
    test_paper_law_settles_at_the_limit();
    test_safe_stop();
    test_invalid_inputs_hold();
    test_health_bits();
    test_init_checks();
    test_adaptive_free_space();
    test_adaptive_estimate();
    test_adaptive_init_checks();
    if (failures != 0) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    printf("all checks passed\n");
    return 0;
}
