/*
 * Internal to the core: the guard around every law (the C twin of _guard and _safe_stop
 * in src/forceimpedance/kernels/controller.py) and the checks of the init functions.
 * Not installed. Every arithmetic expression here and in the laws is written in the
 * order of operations of the Python kernels: with -ffp-contract=off the results are the
 * same doubles (see c/README.md).
 */
#ifndef FORCEIMPEDANCE_INTERNAL_H
#define FORCEIMPEDANCE_INTERNAL_H

#include <math.h>
#include <stddef.h>

#include "forceimpedance/common.h"

/* The per-axis step of a law on its own records (inputs valid): writes *acc, *xref,
 * *vref and advances *s and returns 0, or writes nothing and returns 1 when finite
 * inputs overflow it. */
typedef int (*fic__axis_step)(const void *p, void *s, double x, double v, double fe,
                              double xd, double vd, double ad, double fd, int freeze,
                              double *acc, double *xref, double *vref);

/* Python's min(a, b) and max(a, b) as numba compiles them: b if b < a (b > a) else a
 * (with a NaN, the first argument). */
static inline double fic__min(double a, double b) { return b < a ? b : a; }
static inline double fic__max(double a, double b) { return b > a ? b : a; }

/* The dropout's outputs of axis i: brake to rest where the axis is,
 * acc_ref = -(Bx/Mx) v (0 if not finite), v_ref = 0, x_ref held. */
static inline void fic__safe_stop(const fic_params_head *h, fic_output *out, int i, double v,
                                  unsigned flags)
{
    double brake = -h->Bx / h->Mx * v;
    out->acc_ref[i] = isfinite(brake) ? brake : 0.0;
    out->v_ref[i] = 0.0;
    out->fault[i] = flags | FIC_F_DROPOUT;
}

/* The guard of every law over its n axes; records of p_size and s_size bytes (each
 * starting with fic_params_head, fic_state_head). Inlined into each law's step, where
 * `law` is a constant: the call to the law is direct and inlined too. */
static inline unsigned fic__guard(int n, const void *p_axes, size_t p_size, void *s_axes,
                                  size_t s_size, const fic_input *in, fic_output *out,
                                  fic__axis_step law)
{
    unsigned any = 0u;
    int i;
    if (n > FIC_MAX_AXES) {
        n = FIC_MAX_AXES;
    }
    for (i = 0; i < n; ++i) {
        const void *pa = (const char *)p_axes + (size_t)i * p_size;
        void *sa = (char *)s_axes + (size_t)i * s_size;
        const fic_params_head *ph = (const fic_params_head *)pa;
        fic_state_head *sh = (fic_state_head *)sa;
        unsigned bits = in->health[i] < 64u ? in->health[i] : 0u;
        unsigned flags = bits & FIC_HEALTH_BITS;
        int valid = isfinite(in->x[i]) && isfinite(in->v[i]) && isfinite(in->fe[i]) &&
                    isfinite(in->xd[i]) && isfinite(in->vd[i]) && isfinite(in->ad[i]) &&
                    in->fd[i] >= 0.0;
        double age0 = sh->age;
        if (valid && (bits & FIC_F_STALE) == 0u) {
            sh->age = 0.0;
        } else {
            sh->age += 1.0;
        }
        if (sh->age > ph->max_age) {
            fic__safe_stop(ph, out, i, in->v[i], flags | (valid ? 0u : FIC_F_INVALID));
        } else if (!valid) {
            out->fault[i] = flags | FIC_F_INVALID;
        } else if (law(pa, sa, in->x[i], in->v[i], in->fe[i], in->xd[i], in->vd[i], in->ad[i],
                       in->fd[i], (bits & FIC_F_ACT_SAT) != 0u, &out->acc_ref[i],
                       &out->x_ref[i], &out->v_ref[i]) == 0) {
            out->fault[i] = flags;
        } else {
            /* valid inputs the law overflowed on (outputs held): counted as invalid data,
             * so that a persistent overflow reaches the safe stop after max_age periods */
            out->fault[i] = flags | FIC_F_INVALID;
            sh->age = age0 + 1.0;
            if (sh->age > ph->max_age) {
                fic__safe_stop(ph, out, i, in->v[i], flags | FIC_F_INVALID);
            }
        }
        any |= out->fault[i];
    }
    return any;
}

/* -- the checks of the init functions (forceimpedance.controllers.gains) ------------- */

/* n_axes in 1..6, period in [1e-6, 1] s, max_age >= 0: FIC_OK or the failure. */
fic_status fic__check_common(int n_axes, double period, int max_age);
/* M, B, K of axis i inside its kind's physical range (GAIN_RANGES). */
int fic__mbk_ok(const fic_mbk *g, int axis);
/* A stiffness an axis with a force loop may have (>= FORCE_LOOP_K_MIN). */
int fic__force_loop_k_ok(double k);

#endif /* FORCEIMPEDANCE_INTERNAL_H */
