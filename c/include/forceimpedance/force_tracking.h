/*
 * Force-tracking impedance with an adapted reference (after Seraji & Colbaugh 1997):
 * M (a - ad) = -fe + B (vd - v) + K (xd + rho - x), K rho = kp ef + I.
 * A PI force loop engaged by a contact switch (forceimpedance/force_pi.h), fd the desired
 * force. The C twin of forceimpedance.laws.force_tracking (law "force_tracking").
 */
#ifndef FORCEIMPEDANCE_FORCE_TRACKING_H
#define FORCEIMPEDANCE_FORCE_TRACKING_H

#include "forceimpedance/force_pi.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef fic_force_pi_axis_params fic_force_tracking_axis_params;
typedef fic_force_pi_axis_state fic_force_tracking_axis_state;
typedef fic_force_pi_params fic_force_tracking_params;
typedef fic_force_pi_state fic_force_tracking_state;

/** fic_force_pi_init (the Python defaults: kp 0, ki 40 1/s). */
fic_status fic_force_tracking_init(fic_force_tracking_params *p, int n_axes, double period,
                       const fic_mbk *position, const double *kp, const double *ki,
                       const int *force_axis, const fic_contact_switch *sw, int max_age);

void fic_force_tracking_reset(fic_force_tracking_state *s);

unsigned fic_force_tracking_step(const fic_force_tracking_params *p, fic_force_tracking_state *s,
                     const fic_input *in, fic_output *out);

#ifdef __cplusplus
}
#endif

#endif /* FORCEIMPEDANCE_FORCE_TRACKING_H */
