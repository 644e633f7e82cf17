/*
 * Internal: the baselines' contact switch and integral update (the C twin of switch and
 * finish in src/forceimpedance/laws/force_pi.py).
 */
#ifndef FORCEIMPEDANCE_FORCE_PI_IMPL_H
#define FORCEIMPEDANCE_FORCE_PI_IMPL_H

#include "forceimpedance/force_pi.h"
#include "internal.h"

/* The contact switch and the integral after it (0 at an engagement or a release). */
static inline void fic__force_pi_switch(const fic_force_pi_axis_params *p,
                                        const fic_force_pi_axis_state *s, double x, double f,
                                        double xd, double fd, double *engaged,
                                        double *integral)
{
    *engaged = s->engaged;
    *integral = s->force_integral;
    if (p->force_axis != 0.0) {
        if (*engaged == 0.0) {
            if (fabs(f) >= p->f_on) {
                *engaged = 1.0;
                *integral = 0.0;
            }
        } else if (fabs(f) < p->f_off || (fd > 0.0 && xd < x - p->release)) {
            *engaged = 0.0;
            *integral = 0.0;
        }
    }
}

/* Advance the integral and write the outputs and state, or nothing (1) on overflow. */
static inline int fic__force_pi_finish(const fic_force_pi_axis_params *p,
                                       fic_force_pi_axis_state *s, double ef, double engaged,
                                       double integral, int freeze, double acc, double xc,
                                       double vc, double *o_acc, double *o_x, double *o_v)
{
    double integral_next;
    if (engaged == 0.0) {
        integral_next = 0.0;
    } else if (freeze) {
        integral_next = integral;
    } else {
        integral_next = integral + p->ki_T * ef;
    }
    if (!(isfinite(acc) && isfinite(xc) && isfinite(vc) && isfinite(integral_next))) {
        return 1;
    }
    *o_acc = acc;
    *o_x = xc;
    *o_v = vc;
    s->force_integral = integral_next;
    s->engaged = engaged;
    return 0;
}

/* The baselines' public step over the guard, for a law's static axis_step. */
#define FIC__FORCE_PI_STEP(p, s, in, out, axis_step)                                      \
    fic__guard((p)->n_axes, (p)->axis, sizeof(p)->axis[0], (s)->axis, sizeof(s)->axis[0],  \
               (in), (out), (axis_step))

#endif /* FORCEIMPEDANCE_FORCE_PI_IMPL_H */
