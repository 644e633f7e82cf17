// ctest: the C++17 wrapper compiles with -std=c++17 -Wall -Wextra -pedantic -Werror, and
// its classes step the C laws (the Python docstrings' examples, worked out by hand).
#include <cmath>
#include <cstdio>

#include "forceimpedance/forceimpedance.hpp"

namespace fi = forceimpedance;

static int failures = 0;

static void check(bool ok, const char *what)
{
    if (!ok) {
        std::fprintf(stderr, "CHECK failed: %s\n", what);
        ++failures;
    }
}

static bool near(double a, double b) { return std::fabs(a - b) <= 1e-12 * std::fabs(b); }

int main()
{
    const fic_mbk paper[2] = {{200.0, 1.2e4, 1.8e5}, {200.0, 1.2e4, 1.8e5}};
    const double kf[2] = {40.0, 40.0};
    fic_input in;
    fic_input_init(&in);
    in.fe[0] = 150.0;
    in.xd[0] = 1e-3;
    in.fd[0] = 100.0;
    in.xd[1] = 1e-3;

    fi::ForceImpedance law;
    check(law.init(2, 2e-3, paper, paper, kf, nullptr) == FIC_OK, "init");
    check(law.n_axes() == 2, "n_axes");
    check(law.step(in) == 0u, "step");
    check(near(law.output().acc_ref[0], 0.15), "acc_ref pressing");
    check(near(law.output().acc_ref[1], 0.9), "acc_ref free");
    check(law.state().axis[0].u_push < 0.0, "u_push");
    law.reset();
    check(law.state().axis[0].u_push == 0.0, "reset");
    in.x[1] = NAN;
    check(law.step(in) == fi::kInvalid, "invalid");
    check(near(law.output().acc_ref[1], 0.9), "held");

    fi::Impedance imp;
    check(imp.init(1, 2e-3, paper) == FIC_OK, "impedance init");
    fic_input_init(&in);
    in.xd[0] = 1e-3;
    imp.step(in);
    check(near(imp.output().acc_ref[0], 0.9), "impedance");

    const double kp = 1.0, ki = 40.0;
    fi::Hybrid hyb;
    fi::Parallel par;
    fi::ForceTracking trk;
    check(hyb.init(1, 2e-3, paper, &kp, &ki) == FIC_OK, "hybrid init");
    check(par.init(1, 2e-3, paper, &kp, &ki) == FIC_OK, "parallel init");
    const double kp0 = 0.0;
    check(trk.init(1, 2e-3, paper, &kp0, &ki) == FIC_OK, "tracking init");
    in.fe[0] = 10.0;
    in.fd[0] = 50.0;
    hyb.step(in);
    par.step(in);
    trk.step(in);
    check(near(hyb.output().acc_ref[0], 0.2), "hybrid");
    check(near(par.output().acc_ref[0], 1.1), "parallel");
    check(near(trk.output().acc_ref[0], 0.85), "force tracking");
    // the adaptive law: free space as the paper's law; pressing, the estimate leaves its prior
    fi::ForceImpedanceAdaptive ada;
    check(ada.init(1, 2e-3, paper) == FIC_OK, "adaptive init");
    fic_input_init(&in);
    in.xd[0] = 1e-3;
    in.fd[0] = 50.0;
    check(ada.step(in) == 0u, "adaptive step");
    check(near(ada.output().acc_ref[0], 0.9), "adaptive free space");
    check(ada.state().axis[0].ke_hat == 5e7, "adaptive prior");
    for (int k = 0; k < 200; ++k) {
        in.x[0] = 1e-6 * k;
        in.fe[0] = 2e5 * in.x[0];
        ada.step(in);
    }
    check(ada.state().axis[0].ke_hat < 1e6, "adaptive estimate");
    ada.reset();
    check(ada.state().axis[0].ke_hat == 0.0, "adaptive reset");
    if (failures != 0) {
        std::fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    std::printf("all checks passed\n");
    return 0;
}
