/*
 * The stiffness-adaptive force-impedance controller: the C twin of
 * forceimpedance.laws.adaptive (law "force_impedance_adaptive").
 *
 * The structured law of Fig. 4 (force_impedance.h) run with, at each step, a recursive
 * least-squares estimate of the contact compliance 1/Ke and its standard error (on the
 * high-passed force and position, a dead zone of 3 noise levels, the sign and innovation
 * gates, projection onto [1/ke_max, 1/ke_min]); the integrators' gain scheduled at the
 * upper confidence bound of the stiffness, KF = lambda (1 + Kf/Ke_s) / (1 + Ke_s/slow_from),
 * and the contact damping at the lower, Bf max(1, sqrt(Ke_d / damping_from)), with the
 * admittance's exact ZOH at that damping (recomputed whenever the damping changes: a memo
 * per axis in the state struct, after the records); the reference's and the
 * limit's changes fed into the active integrators, once the estimate is known the
 * surface's estimated motion and a lead on the force, and the push integrator's floor
 * (never behind the surface). Every threshold is in units of the force noise. Free space
 * (|fe| <= 4 noise) is the paper's law. The design: docs/controllers.md and
 * docs/stability.md of the Python package.
 */
#ifndef FORCEIMPEDANCE_FORCE_IMPEDANCE_ADAPTIVE_H
#define FORCEIMPEDANCE_FORCE_IMPEDANCE_ADAPTIVE_H

#include "forceimpedance/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The force noise [N] assumed when the configuration gives none (force_noise = 0). */
#define FIC_DEFAULT_FORCE_NOISE 0.1

/** The estimate and the schedule (the Python StiffnessAdaptation; its ranges). */
typedef struct {
    double bandwidth;    /* force-loop bandwidth lambda [1/s], in [1e-3, 1e4] (15) */
    double ke_min;       /* range of the estimate [N/m], in [1, 1e12], < ke_max (1e2) */
    double ke_max;       /* ... and the prior, in [1, 1e12] (5e7) */
    double damping_from; /* stiffness [N/m] above which the contact damping grows (3e5) */
    double slow_from;    /* stiffness [N/m] at which the bandwidth is halved (1e7) */
    double tau_hp;       /* high-pass time constant [s], in [1e-6, 10] (0.05) */
    double tau_est;      /* memory of the estimate [s], in [1e-6, 10] (0.1) */
    /* the force sensor's noise, standard deviation [N], in [1e-9, 1e3]; 0: the default
     * FIC_DEFAULT_FORCE_NOISE (Python's None) */
    double force_noise;
    double lead;    /* lead time [s] of the limited integrators' inputs, in [0, 1] (0.02) */
    int surface_ff; /* 1: feed the surface's estimated motion forward (1), 0: not */
} fic_stiffness_adaptation;

/** Per-axis parameters (the fields of the Python PARAMS record, in its order). */
typedef struct {
    fic_params_head head; /* max_age [-], Mx [kg], Bx [N s/m] */
    double Kx;            /* free-space stiffness [N/m] */
    double Mf, Bf, Kf;    /* contact impedance [kg, N s/m, N/m] (Bf below ke_damp) */
    double gi;            /* T KF / Kf at the prior ke_max [m/N] (the step schedules its own) */
    double alpha;         /* pull limit factor [-] */
    /* the ZOH of the admittance at Bf (the step recomputes it at the scheduled damping) */
    double p00, p01, p10, p11, g0, g1;
    double period;     /* controller period T [s] */
    double lam;        /* force-loop bandwidth lambda [1/s] */
    double ke_min;     /* range of the stiffness estimate [N/m] */
    double ke_max;     /* ... its prior */
    double ke_damp;    /* Ke_s above which Bf grows as sqrt(Ke_s / ke_damp) [N/m] */
    double ke_slow;    /* lambda falls as 1 / (1 + Ke_s / ke_slow) [N/m] */
    double hp;         /* high-pass coefficient per period, 1 - exp(-T / tau_hp) [-] */
    double tau_hp;     /* its time constant [s] */
    double forget;     /* forgetting factor per accepted sample, exp(-T / tau_est) [-] */
    double max_step;   /* largest change of log Ke_s per period [-] (0.5) */
    double noise;      /* standard deviation of the measured force [N] */
    double lead;       /* lead time [s] */
    double surface_ff; /* weight [-] of the surface feed-forward (1 or 0) */
    double m_lag;      /* 1 - exp(-T Kx / Bx): the impedance's lag of a limit change [-] */
} fic_force_impedance_adaptive_axis_params;

/** Per-axis state (the Python STATE record). */
typedef struct {
    fic_state_head head; /* age [periods] */
    double x_delta;      /* contact displacement [m] */
    double v_delta;      /* its rate [m/s] */
    double u_push;       /* push integrator [m], <= 0 */
    double u_pull;       /* pull integrator [m], >= 0 */
    double ke_hat;       /* the scheduled stiffness Ke_s [N/m] (0: not yet set) */
    double c_hat;        /* compliance estimate 1/Ke [m/N] */
    double p_c;          /* its inverse information [1/N^2] */
    double r_var;        /* weighted mean square of the prediction error [m^2] */
    double n_eff;        /* the weight of that mean [-] */
    double mx, mf;       /* low-passed position [m] and force [N] in contact */
    double in_contact;   /* 1 while |fe| > 4 noise */
    double x_prev;       /* last step's position [m] */
    double f_prev;       /* last step's force [N] */
    double fd_prev;      /* last step's force limit [N] (0 before the first step) */
    double fd_m;         /* the limit through the impedance's lag [N] */
} fic_force_impedance_adaptive_axis_state;

typedef struct {
    int n_axes; /* 1..FIC_MAX_AXES */
    fic_force_impedance_adaptive_axis_params axis[FIC_MAX_AXES];
} fic_force_impedance_adaptive_params;

/**
 * The step's memo of one axis (C only: no Python record has it) of what is a pure function
 * of a few doubles: the admittance's ZOH coefficients, a function of (Mf, bf, Kf, T) alone,
 * and the bounds of the schedule's step, exp(-max_step) and exp(max_step). The step keeps
 * the last values and their arguments and recomputes only when an argument differs from
 * the kept one bit for bit (out of contact bf is the gains' Bf; in contact it changes when
 * the estimate's confidence bound does, i.e. on accepted samples above damping_from).
 * Only finite arguments are kept, so a NaN or infinite bf always recomputes. A memo is a
 * cache, not state: the outputs and the axis states are the same bits as without it.
 * Reset empties it, as does zeroing the state struct (a state struct must be one or the
 * other before its first step, as without the memo); copying the axis records in or out
 * leaves it valid (it depends on no state field).
 */
typedef struct {
    double Mf, bf, Kf, period; /* the arguments of zoh (valid while zoh_held != 0) */
    double zoh[6];             /* p00, p01, p10, p11, g0, g1 at those arguments */
    double zoh_held;           /* 1: the fields above hold a ZOH; 0: empty */
    double max_step;           /* the argument of exp_down, exp_up (valid while exp_held) */
    double exp_down, exp_up;   /* exp(-max_step), exp(max_step) */
    double exp_held;           /* 1: the three fields above hold; 0: empty */
} fic_force_impedance_adaptive_memo;

typedef struct {
    /* the Python STATE records (a state is copied in and out as this array) */
    fic_force_impedance_adaptive_axis_state axis[FIC_MAX_AXES];
    /* C only, after the records: the step's memo of each axis */
    fic_force_impedance_adaptive_memo memo[FIC_MAX_AXES];
} fic_force_impedance_adaptive_state;

/** The Python defaults of StiffnessAdaptation (force_noise 0: the default noise). */
void fic_stiffness_adaptation_init(fic_stiffness_adaptation *a);

/**
 * Fill the parameters from physical gains (what the Python constructor computes:
 * hp = -expm1(-T / tau_hp), forget = exp(-T / tau_est), m_lag = -expm1(-T Kx / Bx), gi at
 * the prior; the ZOH fields by fic_zoh).
 *
 * free[i], contact[i]: Mx, Bx, Kx and Mf, Bf, Kf of axis i in the ranges of
 *   fic_force_impedance_init, Kx and Kf >= 1e-100 (every axis has the force loop);
 *   contact == NULL: free;
 * a: the adaptation (NULL: the defaults), checked against its ranges above; the gain at the
 *   prior, lambda (1 + Kf/ke_max) / (1 + ke_max/slow_from), at most 1e9 1/s;
 * alpha[i]: pull limit factor [-], finite, >= 0 (NULL: 0.25);
 * max_age: periods of stale or invalid data ridden through, >= 0.
 * Returns FIC_OK, or the first failed check.
 */
fic_status fic_force_impedance_adaptive_init(fic_force_impedance_adaptive_params *p,
                                             int n_axes, double period, const fic_mbk *free,
                                             const fic_mbk *contact,
                                             const fic_stiffness_adaptation *a,
                                             const double *alpha, int max_age);

/** Every state field zero (the estimate back to its prior), the age included; the memos
 * emptied. */
void fic_force_impedance_adaptive_reset(fic_force_impedance_adaptive_state *s);

/** Advance every axis one period (as fic_force_impedance_step). */
unsigned fic_force_impedance_adaptive_step(const fic_force_impedance_adaptive_params *p,
                                           fic_force_impedance_adaptive_state *s,
                                           const fic_input *in, fic_output *out);

#ifdef __cplusplus
}
#endif

#endif /* FORCEIMPEDANCE_FORCE_IMPEDANCE_ADAPTIVE_H */
