/* forceimpedance C99 core: inputs, outputs, the ZOH of the admittance, the checks. */
#include <math.h>

#include "forceimpedance/common.h"
#include "internal.h"

void fic_output_init(fic_output *out)
{
    int i;
    for (i = 0; i < FIC_MAX_AXES; ++i) {
        out->acc_ref[i] = 0.0;
        out->x_ref[i] = 0.0;
        out->v_ref[i] = 0.0;
        out->fault[i] = 0u;
    }
}

void fic_input_init(fic_input *in)
{
    int i;
    for (i = 0; i < FIC_MAX_AXES; ++i) {
        in->x[i] = in->v[i] = in->fe[i] = 0.0;
        in->xd[i] = in->vd[i] = in->ad[i] = 0.0;
        in->fd[i] = HUGE_VAL;
        in->health[i] = 0u;
    }
}

/* c = a b, 3x3 */
static void mat3_mul(double a[3][3], double b[3][3], double c[3][3])
{
    int r, k;
    for (r = 0; r < 3; ++r) {
        for (k = 0; k < 3; ++k) {
            c[r][k] = a[r][0] * b[0][k] + a[r][1] * b[1][k] + a[r][2] * b[2][k];
        }
    }
}

/* exp(a) of a 3x3 matrix: a scaled by 2^-s to a 1-norm <= 1/2, the Taylor series to degree
 * 18 (truncation below 1e-24 relative), squared s times. The squarings carry
 * f = exp(.) - I (f <- 2 f + f f), not exp(.) itself: an entry of exp close to 1 (a slow
 * mode beside a fast one, e.g. an overdamped admittance) keeps its distance from 1 to full
 * relative precision instead of losing it to the rounding of 1 + tiny at every squaring. */
static void mat3_expm(double a[3][3], double e[3][3])
{
    enum { DEGREE = 18 };
    double norm = 0.0, f[3][3], t[3][3];
    int r, k, s = 0, m;
    for (k = 0; k < 3; ++k) {
        double col = fabs(a[0][k]) + fabs(a[1][k]) + fabs(a[2][k]);
        norm = col > norm ? col : norm;
    }
    if (!isfinite(norm)) {
        for (r = 0; r < 3; ++r) {
            for (k = 0; k < 3; ++k) {
                e[r][k] = NAN;
            }
        }
        return;
    }
    while (norm > 0.5) {
        norm *= 0.5;
        ++s;
    }
    for (r = 0; r < 3; ++r) {
        for (k = 0; k < 3; ++k) {
            a[r][k] = ldexp(a[r][k], -s);
        }
    }
    /* Horner: f = a (I + a/2 (I + a/3 (... (I + a/DEGREE)))) = exp(a) - I */
    for (r = 0; r < 3; ++r) {
        for (k = 0; k < 3; ++k) {
            f[r][k] = 0.0;
        }
    }
    for (m = DEGREE; m >= 2; --m) {
        mat3_mul(a, f, t);
        for (r = 0; r < 3; ++r) {
            for (k = 0; k < 3; ++k) {
                f[r][k] = (t[r][k] + a[r][k]) / (double)m; /* a (I + f) / m */
            }
        }
    }
    mat3_mul(a, f, t);
    for (r = 0; r < 3; ++r) {
        for (k = 0; k < 3; ++k) {
            f[r][k] = t[r][k] + a[r][k];
        }
    }
    while (s-- > 0) { /* (I + f)^2 = I + (2 f + f f) */
        mat3_mul(f, f, t);
        for (r = 0; r < 3; ++r) {
            for (k = 0; k < 3; ++k) {
                f[r][k] = 2.0 * f[r][k] + t[r][k];
            }
        }
    }
    for (r = 0; r < 3; ++r) {
        for (k = 0; k < 3; ++k) {
            e[r][k] = f[r][k] + ((r == k) ? 1.0 : 0.0);
        }
    }
}

void fic_zoh(double period, double mf, double bf, double kf, double c[6])
{
    /* The augmented matrix of forceimpedance.laws.force_impedance.zoh_coefficients,
     * d/dt [xD, vD, fe] = A [xD, vD, fe], A = [[0, 1, 0], [-Kf/Mf, -Bf/Mf, -1/Mf], 0], is
     * exponentiated balanced: D^-1 A D with D = diag(1, d, Mf d^2), d = max(w, Bf/Mf),
     * w = sqrt(Kf/Mf), is [[0, d, 0], [-w^2/d, -Bf/Mf, -d], 0]: its entries are of one
     * size (w T each for an underdamped axis) where A's differ by (w T)^2, so that the
     * squarings do not amplify the rounding by that ratio; exp(A T) = D exp(D^-1 A D T) D^-1. */
    double a[3][3], e[3][3];
    double w = sqrt(kf / mf), beta = bf / mf;
    double d = w > beta ? w : beta;
    double g;
    if (!(d > 0.0 && isfinite(d))) {
        d = 1.0 / period;
    }
    g = mf * d * d;
    a[0][0] = 0.0;
    a[0][1] = d * period;
    a[0][2] = 0.0;
    a[1][0] = -(kf / mf) / d * period;
    a[1][1] = -beta * period;
    a[1][2] = -d * period;
    a[2][0] = a[2][1] = a[2][2] = 0.0;
    mat3_expm(a, e);
    c[0] = e[0][0];
    c[1] = e[0][1] / d;
    c[2] = d * e[1][0];
    c[3] = e[1][1];
    c[4] = e[0][2] / g;
    c[5] = d * e[1][2] / g;
}

fic_status fic__check_common(int n_axes, double period, int max_age)
{
    if (n_axes < 1 || n_axes > FIC_MAX_AXES) {
        return FIC_E_AXES;
    }
    if (!(period >= 1e-6 && period <= 1.0)) {
        return FIC_E_PERIOD;
    }
    if (max_age < 0) {
        return FIC_E_MAX_AGE;
    }
    return FIC_OK;
}

int fic__mbk_ok(const fic_mbk *g, int axis)
{
    /* GAIN_RANGES: translational axes 0..2, rotational 3..5 (a lever arm of 0.1 m) */
    int rot = axis >= 3;
    double m_lo = rot ? 1e-7 : 1e-3, m_hi = rot ? 1e4 : 1e6;
    double b_hi = rot ? 1e8 : 1e10, k_hi = rot ? 1e10 : 1e12;
    return g->M >= m_lo && g->M <= m_hi && g->B > 0.0 && g->B <= b_hi && g->K >= 0.0 &&
           g->K <= k_hi;
}

int fic__force_loop_k_ok(double k) { return k >= 1e-100; }
