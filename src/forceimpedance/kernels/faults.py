"""Bits of the fault-injection input of the simulation loops (one code per controller
instant on the 1-dof plant, per inner tick on the RCID; :class:`forceimpedance.sim.Fault`
builds them). The controller's own health and fault bits are in
:mod:`forceimpedance.kernels.controller`."""

INJ_FORCE_NAN = 1  # the force reading is NaN
INJ_FORCE_DROPOUT = 2  # the force sensor delivers no new sample (the driver holds the last)
INJ_POSITION_NAN = 4  # the position and velocity readings are NaN (1-dof only)
INJ_FORCE_INF = 8  # the force reading is +inf
