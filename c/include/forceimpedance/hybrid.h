/*
 * Hybrid force/position control (Raibert & Craig 1981): a selected axis is position
 * controlled, M (a - ad) = B (vd - v) + K (xd - x), until contact is detected, then force
 * controlled, M a = kp ef + I - B v; unselected axes stay position controlled.
 * A PI force loop engaged by a contact switch (forceimpedance/force_pi.h), fd the desired
 * force. The C twin of forceimpedance.laws.hybrid (law "hybrid").
 */
#ifndef FORCEIMPEDANCE_HYBRID_H
#define FORCEIMPEDANCE_HYBRID_H

#include "forceimpedance/force_pi.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef fic_force_pi_axis_params fic_hybrid_axis_params;
typedef fic_force_pi_axis_state fic_hybrid_axis_state;
typedef fic_force_pi_params fic_hybrid_params;
typedef fic_force_pi_state fic_hybrid_state;

/** fic_force_pi_init (the Python defaults: kp 1, ki 40 1/s). */
fic_status fic_hybrid_init(fic_hybrid_params *p, int n_axes, double period,
                       const fic_mbk *position, const double *kp, const double *ki,
                       const int *force_axis, const fic_contact_switch *sw, int max_age);

void fic_hybrid_reset(fic_hybrid_state *s);

unsigned fic_hybrid_step(const fic_hybrid_params *p, fic_hybrid_state *s,
                     const fic_input *in, fic_output *out);

#ifdef __cplusplus
}
#endif

#endif /* FORCEIMPEDANCE_HYBRID_H */
