/*
 * forceimpedance C99 core: every law. Include this, or the header of the law you use.
 * See c/README.md for the API, the guard and how the core is checked against the Python
 * package's compiled kernels.
 */
#ifndef FORCEIMPEDANCE_H
#define FORCEIMPEDANCE_H

#include "forceimpedance/common.h"
#include "forceimpedance/force_impedance.h"
#include "forceimpedance/force_impedance_adaptive.h"
#include "forceimpedance/force_pi.h"
#include "forceimpedance/force_tracking.h"
#include "forceimpedance/hybrid.h"
#include "forceimpedance/impedance.h"
#include "forceimpedance/parallel.h"

#endif /* FORCEIMPEDANCE_H */
