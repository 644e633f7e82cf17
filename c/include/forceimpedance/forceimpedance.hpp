// forceimpedance C99 core, a thin C++17 wrapper (header-only).
//
// One class per law around the C structs: the parameters, the state and the held outputs
// by value, no allocation, no exceptions, nothing virtual; every call is the C function of
// the law (forceimpedance/forceimpedance.h, c/README.md). For a ros2_control controller's
// update() or a libfranka control callback:
//
//   forceimpedance::ForceImpedance law;
//   fic_mbk gains[6] = {...};             // Mx, Bx, Kx per axis
//   law.init(6, 2e-3, gains, gains, kf, nullptr);   // in on_configure / before the loop
//   ...
//   fic_input in;  fic_input_init(&in);   // fill x, v, fe, xd, vd, ad, fd, health
//   unsigned faults = law.step(in);       // in update(): real-time safe
//   const fic_output &out = law.output(); // acc_ref, x_ref, v_ref, fault per axis
#ifndef FORCEIMPEDANCE_HPP
#define FORCEIMPEDANCE_HPP

#include "forceimpedance/forceimpedance.h"

namespace forceimpedance {

inline constexpr int kMaxAxes = FIC_MAX_AXES;
inline constexpr unsigned kInvalid = FIC_F_INVALID;
inline constexpr unsigned kStale = FIC_F_STALE;
inline constexpr unsigned kForceSat = FIC_F_FORCE_SAT;
inline constexpr unsigned kActSat = FIC_F_ACT_SAT;
inline constexpr unsigned kDropout = FIC_F_DROPOUT;

namespace detail {

// What every law's class shares: its records, the held outputs, the step and the reset.
template <class Params, class State, unsigned (*Step)(const Params *, State *,
                                                      const fic_input *, fic_output *),
          void (*Reset)(State *)>
class Law {
public:
    Law() noexcept : params_(), state_(), out_() { fic_output_init(&out_); }

    // Advance one period; returns the OR of the axes' fault bits (output() holds the rest).
    unsigned step(const fic_input &in) noexcept { return Step(&params_, &state_, &in, &out_); }

    // Every state field zero (the outputs are kept, as the Python controller keeps them).
    void reset() noexcept { Reset(&state_); }

    const fic_output &output() const noexcept { return out_; }
    int n_axes() const noexcept { return params_.n_axes; }
    // The records, for reading the state or setting a field (see the law's C header).
    Params &params() noexcept { return params_; }
    const Params &params() const noexcept { return params_; }
    State &state() noexcept { return state_; }
    const State &state() const noexcept { return state_; }

protected:
    Params params_;
    State state_;
    fic_output out_;
};

}  // namespace detail

// The force-impedance controller (Fig. 4); with kf == nullptr the new impedance (Fig. 2).
class ForceImpedance
    : public detail::Law<fic_force_impedance_params, fic_force_impedance_state,
                         fic_force_impedance_step, fic_force_impedance_reset> {
public:
    fic_status init(int n_axes, double period, const fic_mbk *free, const fic_mbk *contact,
                    const double *kf, const double *alpha,
                    int max_age = FIC_DEFAULT_MAX_AGE) noexcept
    {
        fic_force_impedance_reset(&state_);
        return fic_force_impedance_init(&params_, n_axes, period, free, contact, kf, alpha,
                                        max_age);
    }
};

// The stiffness-adaptive force-impedance controller (adaptation == nullptr: the defaults of
// fic_stiffness_adaptation_init; contact == nullptr: free).
class ForceImpedanceAdaptive
    : public detail::Law<fic_force_impedance_adaptive_params, fic_force_impedance_adaptive_state,
                         fic_force_impedance_adaptive_step, fic_force_impedance_adaptive_reset> {
public:
    fic_status init(int n_axes, double period, const fic_mbk *free,
                    const fic_mbk *contact = nullptr,
                    const fic_stiffness_adaptation *adaptation = nullptr,
                    const double *alpha = nullptr, int max_age = FIC_DEFAULT_MAX_AGE) noexcept
    {
        fic_force_impedance_adaptive_reset(&state_);
        return fic_force_impedance_adaptive_init(&params_, n_axes, period, free, contact,
                                                 adaptation, alpha, max_age);
    }
};

// Conventional impedance (Fig. 1); with kf the force loop through Kd (Fig. 5).
class Impedance : public detail::Law<fic_impedance_params, fic_impedance_state,
                                     fic_impedance_step, fic_impedance_reset> {
public:
    fic_status init(int n_axes, double period, const fic_mbk *imp, const double *kf = nullptr,
                    const double *alpha = nullptr,
                    int max_age = FIC_DEFAULT_MAX_AGE) noexcept
    {
        fic_impedance_reset(&state_);
        return fic_impedance_init(&params_, n_axes, period, imp, kf, alpha, max_age);
    }
};

namespace detail {

// The baselines (a PI force loop engaged by a contact switch).
template <unsigned (*Step)(const fic_force_pi_params *, fic_force_pi_state *,
                           const fic_input *, fic_output *)>
class Baseline : public Law<fic_force_pi_params, fic_force_pi_state, Step, fic_force_pi_reset> {
public:
    fic_status init(int n_axes, double period, const fic_mbk *position, const double *kp,
                    const double *ki, const int *force_axis = nullptr,
                    const fic_contact_switch *sw = nullptr,
                    int max_age = FIC_DEFAULT_MAX_AGE) noexcept
    {
        fic_force_pi_reset(&this->state_);
        return fic_force_pi_init(&this->params_, n_axes, period, position, kp, ki, force_axis,
                                 sw, max_age);
    }
};

}  // namespace detail

class Hybrid : public detail::Baseline<fic_hybrid_step> {};
class Parallel : public detail::Baseline<fic_parallel_step> {};
class ForceTracking : public detail::Baseline<fic_force_tracking_step> {};

}  // namespace forceimpedance

#endif  // FORCEIMPEDANCE_HPP
