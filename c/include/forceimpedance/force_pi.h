/*
 * What the baselines share (hybrid, parallel, force_tracking): a PI force loop
 * kp ef + I, I' = ki ef, ef = fd - fe, engaged on the force-controlled axes by a contact
 * switch with hysteresis (engaged when |fe| >= f_on, released when |fe| < f_off or, where
 * fd > 0, when the reference xd has withdrawn more than `release` behind x); I is zero
 * while released. fd is the desired force, not a limit. The C twin of
 * forceimpedance.laws.force_pi.
 */
#ifndef FORCEIMPEDANCE_FORCE_PI_H
#define FORCEIMPEDANCE_FORCE_PI_H

#include "forceimpedance/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Per-axis parameters (the Python PARAMS record of the baselines). */
typedef struct {
    fic_params_head head; /* max_age [-], Mx [kg], Bx [N s/m]: the position gains M, B */
    double Kx;            /* position stiffness [N/m] */
    double kp;            /* proportional force gain [-] */
    double ki_T;          /* integral force gain times the period, T ki [-] */
    double force_axis;    /* 1 where the axis is force controlled, else 0 */
    double f_on, f_off;   /* contact switch thresholds [N] */
    double release;       /* withdrawal behind the tool that releases [m] */
} fic_force_pi_axis_params;

/** Per-axis state. */
typedef struct {
    fic_state_head head;   /* age [periods] */
    double force_integral; /* I [N] */
    double engaged;        /* contact switch: 1 engaged, 0 released */
} fic_force_pi_axis_state;

typedef struct {
    int n_axes;
    fic_force_pi_axis_params axis[FIC_MAX_AXES];
} fic_force_pi_params;

typedef struct {
    fic_force_pi_axis_state axis[FIC_MAX_AXES];
} fic_force_pi_state;

/** The contact switch (Python: ContactSwitch). */
typedef struct {
    double f_on;    /* |fe| [N] at or above which contact is declared, > 0 (default 5) */
    double f_off;   /* |fe| [N] below which it is lost, 0 < f_off < f_on (default 1) */
    double release; /* withdrawal [m] that releases, > 0 (default 1e-3) */
} fic_contact_switch;

/**
 * Fill a baseline's parameters: position[i] = (M, B, K) of axis i (ranges as
 * fic_force_impedance_init), kp[i] >= 0 [-], ki[i] >= 0 [1/s] (finite), force_axis[i]
 * 0 or 1 (NULL: every axis force controlled), sw the contact switch (NULL: the default
 * 5 N, 1 N, 1 mm), max_age >= 0.
 */
fic_status fic_force_pi_init(fic_force_pi_params *p, int n_axes, double period,
                             const fic_mbk *position, const double *kp, const double *ki,
                             const int *force_axis, const fic_contact_switch *sw,
                             int max_age);

void fic_force_pi_reset(fic_force_pi_state *s);

#ifdef __cplusplus
}
#endif

#endif /* FORCEIMPEDANCE_FORCE_PI_H */
