/* The stiffness-adaptive force-impedance controller: the C twin of
 * forceimpedance.laws.adaptive (adaptive_schedule, prior, _estimate, step) with
 * forceimpedance.kernels.zoh.zoh_admittance, every expression in the kernels' order. */
#include "forceimpedance/force_impedance_adaptive.h"
#include "internal.h"

#include <stdint.h>
#include <string.h>

/* Thresholds in units of the force noise (contact, the estimate's smallest force change,
 * the surface feed-forward's dead band per period), the confidence bound's standard errors,
 * the innovation gate, the log step of the schedule (laws/adaptive.py). */
#define FIA_N_CONTACT 4.0
#define FIA_N_EXCITE 3.0
#define FIA_N_BAND 4.0
#define FIA_N_SE 2.0
#define FIA_N_GATE 3.0
#define FIA_LOG_STEP_MAX 0.5

typedef fic_force_impedance_adaptive_axis_params fia_params;
typedef fic_force_impedance_adaptive_axis_state fia_state;
typedef fic_force_impedance_adaptive_memo fia_memo;

/* What the guard hands the axis step as its parameters: a copy of the axis's head (what
 * the guard reads), the axis's parameters and its memo (in the state struct, after the
 * records, where the guard's per-axis state pointer does not reach). */
typedef struct {
    fic_params_head head;
    const fia_params *p;
    fia_memo *memo;
} fia_axis_args;

/* The exact ZOH of mf xD'' + bf xD' + kf xD = -fe over t: c = (p00, p01, p10, p11, g0, g1),
 * scaling and squaring of a degree-12 Taylor series (kernels/zoh.py, zoh_admittance). */
static void fia_zoh_admittance(double mf, double bf, double kf, double t, double c[6])
{
    double a01 = t;
    double a10 = -kf / mf * t;
    double a11 = -bf / mf * t;
    double b1 = -t / mf;
    double norm = fic__max(a01, fabs(a10) + fabs(a11) + fabs(b1));
    double scale = 1.0;
    double q00 = 1.0, q01 = 0.0, q10 = 0.0, q11 = 1.0, h0 = 0.0, h1 = 0.0;
    int sq = 0, k;
    while (norm > 0.25) {
        norm *= 0.5;
        sq += 1;
    }
    for (k = 0; k < sq; ++k) { /* 0.5**sq: exact (powers of two) */
        scale *= 0.5;
    }
    a01 *= scale;
    a10 *= scale;
    a11 *= scale;
    b1 *= scale;
    for (k = 12; k > 0; --k) {
        double r = 1.0 / (double)k;
        double m00 = a01 * q10, m01 = a01 * q11, m0g = a01 * h1;
        double m10 = a10 * q00 + a11 * q10;
        double m11 = a10 * q01 + a11 * q11;
        double m1g = a10 * h0 + a11 * h1 + b1;
        q00 = 1.0 + r * m00;
        q01 = r * m01;
        h0 = r * m0g;
        q10 = r * m10;
        q11 = 1.0 + r * m11;
        h1 = r * m1g;
    }
    for (k = 0; k < sq; ++k) {
        double n00 = q00 * q00 + q01 * q10;
        double n01 = q00 * q01 + q01 * q11;
        double n10 = q10 * q00 + q11 * q10;
        double n11 = q10 * q01 + q11 * q11;
        double g0 = q00 * h0 + q01 * h1 + h0;
        double g1 = q10 * h0 + q11 * h1 + h1;
        q00 = n00;
        q01 = n01;
        q10 = n10;
        q11 = n11;
        h0 = g0;
        h1 = g1;
    }
    c[0] = q00;
    c[1] = q01;
    c[2] = q10;
    c[3] = q11;
    c[4] = h0;
    c[5] = h1;
}

/* The bits of a double (a memo's key is compared bit for bit: the same bits in, the same
 * bits out). */
static uint64_t fia_bits(double a)
{
    uint64_t u;
    memcpy(&u, &a, sizeof u);
    return u;
}

/* The ZOH at (mf, bf, kf, t) from the memo if it holds these arguments bit for bit, else
 * computed (and kept if every argument is finite): the same bits either way. */
static void fia_zoh_memo(fia_memo *m, double mf, double bf, double kf, double t, double c[6])
{
    int k;
    if (m->zoh_held != 0.0 &&
        ((fia_bits(bf) ^ fia_bits(m->bf)) | (fia_bits(mf) ^ fia_bits(m->Mf)) |
         (fia_bits(kf) ^ fia_bits(m->Kf)) | (fia_bits(t) ^ fia_bits(m->period))) == 0u) {
        for (k = 0; k < 6; ++k) {
            c[k] = m->zoh[k];
        }
        return;
    }
    fia_zoh_admittance(mf, bf, kf, t, c);
    if (isfinite(mf) && isfinite(bf) && isfinite(kf) && isfinite(t)) {
        m->Mf = mf;
        m->bf = bf;
        m->Kf = kf;
        m->period = t;
        for (k = 0; k < 6; ++k) {
            m->zoh[k] = c[k];
        }
        m->zoh_held = 1.0;
    } else {
        m->zoh_held = 0.0;
    }
}

/* exp(-step) and exp(step) from the memo if it holds this step bit for bit, else computed
 * (and kept if finite): the same bits either way. */
static void fia_exp_memo(fia_memo *m, double step, double *down, double *up)
{
    if (m->exp_held != 0.0 && fia_bits(step) == fia_bits(m->max_step)) {
        *down = m->exp_down;
        *up = m->exp_up;
        return;
    }
    *down = exp(-step);
    *up = exp(step);
    if (isfinite(step)) {
        m->max_step = step;
        m->exp_down = *down;
        m->exp_up = *up;
        m->exp_held = 1.0;
    } else {
        m->exp_held = 0.0;
    }
}

/* adaptive_schedule: the integrators' gain per period at the gain's stiffness ke and the
 * contact damping at the damping's ke_d. */
static void fia_schedule(const fia_params *p, double ke, double ke_d, double *gi, double *bf)
{
    double lam = p->lam / (1.0 + ke / p->ke_slow);
    *gi = p->period * lam * (1.0 / ke + 1.0 / p->Kf);
    *bf = p->Bf * fic__max(1.0, sqrt(ke_d / p->ke_damp));
}

/* What _estimate returns (not yet stored). */
typedef struct {
    double ke, ke_d;
    int known;
    double c, se, pc, rv, ne, mx, mf, contact, hf;
} fia_estimate_t;

/* _estimate: one update of the compliance estimate (inputs valid). */
static void fia_estimate(const fia_params *p, const fia_state *s, fia_memo *memo, double x,
                         double f, double fd, fia_estimate_t *r)
{
    double ke_old = s->ke_hat > 0.0 ? s->ke_hat : p->ke_max;
    /* prior: 1/ke_max with the information of one sample at the excitation threshold */
    double c0 = 1.0 / p->ke_max;
    double f0 = FIA_N_EXCITE * p->noise;
    double p0 = 1.0 / (f0 * f0);
    double threshold = FIA_N_CONTACT * p->noise;
    double hx, hf, mx, mf, c, pc, rv, ne, e, se, lower, target, down, up;
    int regulating, outlier;
    if (0.0 < fd && fd < 2.0 * threshold) {
        threshold = 0.5 * fd;
    }
    if (fabs(f) <= threshold || s->in_contact == 0.0) {
        r->ke = p->ke_max;
        r->ke_d = p->ke_min;
        r->known = 0;
        r->c = c0;
        r->se = HUGE_VAL;
        r->pc = p0;
        r->rv = 0.0;
        r->ne = 0.0;
        r->mx = x;
        r->mf = f;
        r->contact = fabs(f) <= threshold ? 0.0 : 1.0;
        r->hf = 0.0;
        return;
    }
    hx = x - s->mx;
    hf = f - s->mf;
    mx = s->mx + p->hp * hx;
    mf = s->mf + p->hp * hf;
    c = s->c_hat;
    pc = s->p_c;
    rv = s->r_var;
    ne = s->n_eff;
    e = hx - c * hf;
    regulating = s->u_push < 0.0 || s->u_pull > 0.0;
    outlier = regulating && ne > 0.0 && e * hf > 0.0 && e * e > FIA_N_GATE * FIA_N_GATE * rv;
    if (fabs(hf) > FIA_N_EXCITE * p->noise && hf * hx > 0.0 && !outlier) {
        double lam = p->forget;
        double den = lam + pc * hf * hf;
        c = c + pc * hf / den * e;
        pc = fic__min(pc / den, p0);
        ne = lam * ne + 1.0;
        rv = rv + (e * e - rv) / ne;
        c = fic__min(fic__max(c, 1.0 / p->ke_max), 1.0 / p->ke_min);
    }
    se = ne > 0.0 ? sqrt(rv * pc) : HUGE_VAL;
    lower = c - FIA_N_SE * se;
    target = lower * p->ke_max <= 1.0 ? p->ke_max : 1.0 / lower;
    fia_exp_memo(memo, p->max_step, &down, &up); /* exp(-max_step), exp(max_step) */
    r->ke = fic__min(fic__max(target, ke_old * down), ke_old * up);
    r->ke_d = 1.0 / fic__min(1.0 / p->ke_min, c + FIA_N_SE * se);
    r->known = lower > 0.0;
    r->c = c;
    r->se = se;
    r->pc = pc;
    r->rv = rv;
    r->ne = ne;
    r->mx = mx;
    r->mf = mf;
    r->contact = 1.0;
    r->hf = hf;
}

static int fia_axis(const void *pv, void *sv, double x, double v, double f, double xd,
                    double vd, double ad, double fd, int freeze, double *o_acc, double *o_x,
                    double *o_v)
{
    const fia_axis_args *args = (const fia_axis_args *)pv;
    const fia_params *p = args->p;
    fia_state *s = (fia_state *)sv;
    fia_estimate_t est;
    double gi, bf, x_d, v_d, u_push, u_pull, w, fd0, fdm, u, vr, ar, a_d, acc, xc, vc;
    double z[6], xn, vn, up, ul, c, se;
    int active;
    fia_estimate(p, s, args->memo, x, f, fd, &est);
    c = est.c;
    se = est.se;
    fia_schedule(p, est.ke, est.ke_d, &gi, &bf);
    if (est.contact == 0.0) {
        bf = p->Bf; /* no contact mode to damp: the admittance returns at the paper's rate */
    }
    x_d = s->x_delta;
    v_d = s->v_delta;
    u_push = s->u_push;
    u_pull = s->u_pull;
    w = est.known ? p->surface_ff : 0.0;
    if (w > 0.0) {
        /* the surface's estimated displacement this period, x - c fe differenced; only the
         * safe side, beyond a dead band in units of the noise */
        double ds = w * ((x - s->x_prev) - c * (f - s->f_prev));
        double band = FIA_N_BAND * p->noise * c;
        if (u_push < 0.0 && ds < -band && f > fd) {
            u_push = u_push + ds + band;
        }
        if (u_pull > 0.0 && ds > band && f < -p->alpha * fd) {
            u_pull = u_pull + ds - band;
        }
    }
    /* the limit feed-forward and the limit through the impedance's lag */
    fd0 = s->fd_prev;
    fdm = fd;
    if (isfinite(fd) && isfinite(fd0) && s->ke_hat != 0.0) {
        fdm = s->fd_m + p->m_lag * (fd - s->fd_m);
    }
    if (isfinite(fd) && isfinite(fd0) && fd != fd0 && s->ke_hat != 0.0) {
        double dq = (fd - fd0) * (fic__max(1.0 / p->ke_max, c - FIA_N_SE * se) + 1.0 / p->Kf);
        if (u_push < 0.0) {
            u_push = fic__min(0.0, u_push + dq);
        }
        if (u_pull > 0.0) {
            u_pull = fic__max(0.0, u_pull - p->alpha * dq);
        }
    }
    u = u_push + u_pull;
    /* an active integrator follows the reference (feed-forward) */
    active = (u_push < 0.0) | (u_pull > 0.0);
    vr = active ? 0.0 : vd;
    ar = active ? 0.0 : ad;
    a_d = (-f - bf * v_d - p->Kf * x_d) / p->Mf;
    acc = ar + a_d + (p->head.Bx * (vr + v_d - v) + p->Kx * (xd + x_d + u - x)) / p->head.Mx;
    xc = xd + x_d + u;
    vc = vr + v_d;
    fia_zoh_memo(args->memo, p->Mf, bf, p->Kf, p->period, z);
    xn = z[0] * x_d + z[1] * v_d + z[4] * f;
    vn = z[2] * x_d + z[3] * v_d + z[5] * f;
    if (freeze) {
        up = u_push;
        ul = u_pull;
    } else {
        double ff = p->period * vd;
        double lead = est.known ? p->lead * est.hf / p->tau_hp : 0.0;
        double alpha = p->alpha;
        double afd = alpha != 0.0 ? alpha * fdm : 0.0;
        up = u_push + gi * (fdm - f - lead);
        if (u_push < 0.0) {
            up -= ff;
        }
        up = fic__min(0.0, up);
        /* the floor: the push integrator never wound back behind the surface */
        if (up < 0.0) {
            double cu, floor_;
            if (f > fd) {
                cu = fic__min(1.0 / p->ke_min, c + FIA_N_SE * se);
            } else {
                cu = fic__max(1.0 / p->ke_max, c - FIA_N_SE * se);
            }
            floor_ = x - xd - cu * fic__max(f, 0.0);
            up = fic__max(up, fic__min(0.0, floor_));
        }
        ul = u_pull + gi * (-afd - f - lead);
        if (u_pull > 0.0) {
            ul -= ff;
        }
        ul = fic__max(0.0, ul);
    }
    /* every result finite (x - x: 0 if x is finite, NaN if not; a sum of zeros is zero):
     * the kernel's isfinite checks, without a branch each */
    if (!((est.mx - est.mx) + (est.mf - est.mf) + (c - c) + (est.pc - est.pc) +
              (est.rv - est.rv) + (acc - acc) + (xc - xc) + (vc - vc) + (xn - xn) +
              (vn - vn) + (up - up) + (ul - ul) ==
          0.0)) {
        return 1;
    }
    *o_acc = acc;
    *o_x = xc;
    *o_v = vc;
    s->x_delta = xn;
    s->v_delta = vn;
    s->u_push = up;
    s->u_pull = ul;
    s->ke_hat = est.ke;
    s->c_hat = c;
    s->p_c = est.pc;
    s->r_var = est.rv;
    s->n_eff = est.ne;
    s->mx = est.mx;
    s->mf = est.mf;
    s->in_contact = est.contact;
    s->x_prev = x;
    s->f_prev = f;
    s->fd_prev = fd;
    s->fd_m = fdm;
    return 0;
}

unsigned fic_force_impedance_adaptive_step(const fic_force_impedance_adaptive_params *p,
                                           fic_force_impedance_adaptive_state *s,
                                           const fic_input *in, fic_output *out)
{
    fia_axis_args args[FIC_MAX_AXES];
    int i, n = p->n_axes < FIC_MAX_AXES ? p->n_axes : FIC_MAX_AXES;
    for (i = 0; i < n; ++i) {
        args[i].head = p->axis[i].head;
        args[i].p = &p->axis[i];
        args[i].memo = &s->memo[i];
    }
    return fic__guard(n, args, sizeof args[0], s->axis, sizeof s->axis[0], in, out, fia_axis);
}

void fic_force_impedance_adaptive_reset(fic_force_impedance_adaptive_state *s)
{
    int i;
    for (i = 0; i < FIC_MAX_AXES; ++i) {
        fia_state *a = &s->axis[i];
        a->head.age = a->x_delta = a->v_delta = a->u_push = a->u_pull = 0.0;
        a->ke_hat = a->c_hat = a->p_c = a->r_var = a->n_eff = a->mx = a->mf = 0.0;
        a->in_contact = a->x_prev = a->f_prev = a->fd_prev = a->fd_m = 0.0;
    }
    for (i = 0; i < FIC_MAX_AXES; ++i) { /* the memos emptied */
        fia_memo *m = &s->memo[i];
        int k;
        m->Mf = m->bf = m->Kf = m->period = m->zoh_held = 0.0;
        m->max_step = m->exp_down = m->exp_up = m->exp_held = 0.0;
        for (k = 0; k < 6; ++k) {
            m->zoh[k] = 0.0;
        }
    }
}

void fic_stiffness_adaptation_init(fic_stiffness_adaptation *a)
{
    a->bandwidth = 15.0;
    a->ke_min = 1e2;
    a->ke_max = 5e7;
    a->damping_from = 3e5;
    a->slow_from = 1e7;
    a->tau_hp = 0.05;
    a->tau_est = 0.1;
    a->force_noise = 0.0;
    a->lead = 0.02;
    a->surface_ff = 1;
}

/* StiffnessAdaptation's checks (its sanity ranges). */
static int fia_adaptation_ok(const fic_stiffness_adaptation *a)
{
    const double k_lo = 1.0, k_hi = 1e12;
    return a->bandwidth >= 1e-3 && a->bandwidth <= 1e4 && a->ke_min >= k_lo &&
           a->ke_min <= k_hi && a->ke_max >= k_lo && a->ke_max <= k_hi &&
           a->ke_min < a->ke_max && a->damping_from >= k_lo && a->damping_from <= k_hi &&
           a->slow_from >= k_lo && a->slow_from <= k_hi && a->tau_hp >= 1e-6 &&
           a->tau_hp <= 10.0 && a->tau_est >= 1e-6 && a->tau_est <= 10.0 &&
           (a->force_noise == 0.0 || (a->force_noise >= 1e-9 && a->force_noise <= 1e3)) &&
           a->lead >= 0.0 && a->lead <= 1.0 && (a->surface_ff == 0 || a->surface_ff == 1);
}

fic_status fic_force_impedance_adaptive_init(fic_force_impedance_adaptive_params *p,
                                             int n_axes, double period, const fic_mbk *free,
                                             const fic_mbk *contact,
                                             const fic_stiffness_adaptation *a,
                                             const double *alpha, int max_age)
{
    fic_stiffness_adaptation defaults;
    fic_status st;
    int i;
    if (p == NULL || free == NULL) {
        return FIC_E_NULL;
    }
    if (contact == NULL) {
        contact = free;
    }
    if (a == NULL) {
        fic_stiffness_adaptation_init(&defaults);
        a = &defaults;
    }
    st = fic__check_common(n_axes, period, max_age);
    if (st != FIC_OK) {
        return st;
    }
    if (!fia_adaptation_ok(a)) {
        return FIC_E_GAIN;
    }
    p->n_axes = n_axes;
    for (i = 0; i < FIC_MAX_AXES; ++i) {
        fia_params *r = &p->axis[i];
        double al, kf_gain, c[6];
        if (i >= n_axes) { /* unused axes: a harmless copy of axis 0's records */
            *r = p->axis[0];
            continue;
        }
        al = alpha != NULL ? alpha[i] : 0.25;
        /* StiffnessAdaptation.kf at the prior: the record's KF */
        kf_gain = a->bandwidth * (1.0 + contact[i].K / a->ke_max) / (1.0 + a->ke_max /
                                                                        a->slow_from);
        if (!fic__mbk_ok(&free[i], i) || !fic__mbk_ok(&contact[i], i) ||
            !(kf_gain >= 0.0 && kf_gain <= 1e9) || !(al >= 0.0 && isfinite(al)) ||
            !(fic__force_loop_k_ok(free[i].K) && fic__force_loop_k_ok(contact[i].K))) {
            return FIC_E_GAIN;
        }
        r->head.max_age = (double)max_age;
        r->head.Mx = free[i].M;
        r->head.Bx = free[i].B;
        r->Kx = free[i].K;
        r->Mf = contact[i].M;
        r->Bf = contact[i].B;
        r->Kf = contact[i].K;
        r->gi = kf_gain > 0.0 ? period * kf_gain / contact[i].K : 0.0;
        r->alpha = al;
        fic_zoh(period, contact[i].M, contact[i].B, contact[i].K, c);
        r->p00 = c[0];
        r->p01 = c[1];
        r->p10 = c[2];
        r->p11 = c[3];
        r->g0 = c[4];
        r->g1 = c[5];
        r->period = period;
        r->lam = a->bandwidth;
        r->ke_min = a->ke_min;
        r->ke_max = a->ke_max;
        r->ke_damp = a->damping_from;
        r->ke_slow = a->slow_from;
        r->hp = -expm1(-period / a->tau_hp);
        r->tau_hp = a->tau_hp;
        r->forget = exp(-period / a->tau_est);
        r->max_step = FIA_LOG_STEP_MAX;
        r->noise = a->force_noise == 0.0 ? FIC_DEFAULT_FORCE_NOISE : a->force_noise;
        r->lead = a->lead;
        r->surface_ff = a->surface_ff ? 1.0 : 0.0;
        r->m_lag = -expm1(-period * r->Kx / r->head.Bx);
    }
    return FIC_OK;
}

#undef FIA_N_CONTACT
#undef FIA_N_EXCITE
#undef FIA_N_BAND
#undef FIA_N_SE
#undef FIA_N_GATE
#undef FIA_LOG_STEP_MAX
