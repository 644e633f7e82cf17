"""Compiled kernels: every control law, contact law and plant model once, in the subset of
Python that numba compiles (plain Python on numpy arrays without it).

Nothing here imports from the rest of the package: the controllers, plants, simulators and
analysis are built on these functions and their named layouts.
"""
