/*
 * Parallel force/position control (Chiaverini & Sciavicco 1993): the PD position loop and
 * the PI force loop act together, M (a - ad) = B (vd - v) + K (xd - x) + kp ef + I.
 * A PI force loop engaged by a contact switch (forceimpedance/force_pi.h), fd the desired
 * force. The C twin of forceimpedance.laws.parallel (law "parallel").
 */
#ifndef FORCEIMPEDANCE_PARALLEL_H
#define FORCEIMPEDANCE_PARALLEL_H

#include "forceimpedance/force_pi.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef fic_force_pi_axis_params fic_parallel_axis_params;
typedef fic_force_pi_axis_state fic_parallel_axis_state;
typedef fic_force_pi_params fic_parallel_params;
typedef fic_force_pi_state fic_parallel_state;

/** fic_force_pi_init (the Python defaults: kp 1, ki 40 1/s). */
fic_status fic_parallel_init(fic_parallel_params *p, int n_axes, double period,
                       const fic_mbk *position, const double *kp, const double *ki,
                       const int *force_axis, const fic_contact_switch *sw, int max_age);

void fic_parallel_reset(fic_parallel_state *s);

unsigned fic_parallel_step(const fic_parallel_params *p, fic_parallel_state *s,
                     const fic_input *in, fic_output *out);

#ifdef __cplusplus
}
#endif

#endif /* FORCEIMPEDANCE_PARALLEL_H */
