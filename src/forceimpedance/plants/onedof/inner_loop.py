"""The 1-dof plant: a mass driven through an inner acceleration loop.

The inner loop linearises the mass and compensates the measured contact force, so the
mass's acceleration follows the acceleration reference through ``Gaa(s)`` (Fig. 1):

* ``ideal``: ``Gaa = 1``, the acceleration equals the held reference;
* ``first_order``: ``Gaa = w / (s + w)``, bandwidth ``w``;
* ``second_order``: ``Gaa = w^2 / (s^2 + 2 z w s + w^2)``, by default ``w = 400 rad/s`` and
  ``z = 1/sqrt(2)`` (so ``w`` is also the -3 dB bandwidth), its input sampled and held at
  the inner-loop period.

The plant is linear between samples, so it is discretised exactly (matrix exponential)
at the plant step: the step sets where the state is observed, not the accuracy.
The 6-dof RCID (:mod:`forceimpedance.plants.rcid`) replaces this by a nonlinear multibody
model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.errors import ParameterError

if TYPE_CHECKING:
    import control as ct

INNER_LOOP_KINDS = ("ideal", "first_order", "second_order")


#: Bandwidth w of the first- and second-order models [rad/s]: beyond these the models' state
#: matrices leave float range in the analysis (1e308 gave an overflow, not an error).
BANDWIDTH_RANGE = (1.0, 1e7)
#: Damping ratio z of the second-order model [-].
DAMPING_RANGE = (1e-3, 100.0)


@strict_kwargs
@dataclass(frozen=True)
class InnerLoop:
    """Model of the closed inner acceleration loop.

    Parameters
    ----------
    kind : {"second_order", "first_order", "ideal"}
        ``Gaa(s)``: ``w^2 / (s^2 + 2 z w s + w^2)``, ``w / (s + w)`` or 1 (module
        docstring); default ``"second_order"``.
    bandwidth : float
        Bandwidth w [rad/s] of the first- and second-order models, in
        :data:`BANDWIDTH_RANGE` (default 400, the paper's inner loop).
    damping : float
        Damping ratio z [-] of the second-order model, in :data:`DAMPING_RANGE` (default
        1/sqrt(2)).
    acc_limit : float
        What the actuators can deliver [m/s^2], > 0 (inf: no limit): the acceleration
        reference is clipped to +-acc_limit and the controller told (``F_ACT_SAT``).

    Raises
    ------
    ParameterError
        If ``kind`` is unknown or a value is out of its range.

    Examples
    --------
    >>> from forceimpedance import InnerLoop
    >>> loop = InnerLoop()
    >>> loop.kind, loop.bandwidth
    ('second_order', 400.0)
    >>> a, b = loop.state_space()  # state [x, v, a, a']
    >>> a.shape, b
    ((4, 4), array([     0.,      0.,      0., 160000.]))
    >>> float(loop.transfer_function().dcgain())
    1.0
    """

    kind: str = "second_order"
    bandwidth: float = 400.0
    damping: float = 2.0**-0.5
    acc_limit: float = float("inf")

    def __post_init__(self):
        if self.kind not in INNER_LOOP_KINDS:
            raise ParameterError(
                f"inner_loop must be one of {', '.join(INNER_LOOP_KINDS)}, got {self.kind!r}"
            )
        object.__setattr__(self, "bandwidth", v.bounded(
            "inner_bandwidth", self.bandwidth, *BANDWIDTH_RANGE, "rad/s",
            "an acceleration loop of 0.16 Hz to 1.6 MHz"))  # fmt: skip
        object.__setattr__(self, "damping", v.bounded(
            "inner_damping", self.damping, *DAMPING_RANGE, "",
            "a damping ratio, from nearly undamped to overdamped"))  # fmt: skip
        a = self.acc_limit
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not a > 0:
            raise ParameterError(f"acc_limit must be > 0 [m/s^2] (inf: none), got {a!r}")
        object.__setattr__(self, "acc_limit", float(a))

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """Continuous (A, B) of the plant driven by the inner loop.

        State ``[x, v]`` (ideal), ``[x, v, a]`` (first order) or ``[x, v, a, a']`` (second
        order) in [m], [m/s], [m/s^2], [m/s^3]; input: the held acceleration reference
        [m/s^2].

        Returns
        -------
        a : np.ndarray
            Shape (n, n), ``x' = A x + B u``.
        b : np.ndarray
            Shape (n,).
        """
        if self.kind == "ideal":
            a = np.array([[0.0, 1.0], [0.0, 0.0]])
            b = np.array([0.0, 1.0])
            return a, b
        w, z = self.bandwidth, self.damping
        if self.kind == "first_order":
            a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -w]])
            return a, np.array([0.0, 0.0, w])
        a = np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, -(w**2), -2.0 * z * w],
            ]
        )
        b = np.array([0.0, 0.0, 0.0, w**2])
        return a, b

    def transfer_function(self) -> ct.TransferFunction:
        """Gaa(s), acceleration over acceleration reference.

        Returns
        -------
        control.TransferFunction
        """
        import control as ct

        if self.kind == "ideal":
            return ct.tf([1.0], [1.0])
        w, z = self.bandwidth, self.damping
        if self.kind == "first_order":
            return ct.tf([w], [1.0, w])
        return ct.tf([w**2], [1.0, 2.0 * z * w, w**2])


def discretize(
    a: np.ndarray, b: np.ndarray, dt: float, steps: int
) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH transition of ``x' = A x + B u`` after 1..steps steps of ``dt``.

    Parameters
    ----------
    a : np.ndarray
        State matrix, shape (n, n) (:meth:`InnerLoop.state_space`).
    b : np.ndarray
        Input vector, shape (n,).
    dt : float
        Step [s].
    steps : int
        Number of steps, >= 1 (the plant steps of one inner-loop period).

    Returns
    -------
    phi : np.ndarray
        Shape (steps, n, n).
    gamma : np.ndarray
        Shape (steps, n): the state after j+1 steps of a held input u is
        ``phi[j] @ x0 + gamma[j] * u``.

    Examples
    --------
    >>> from forceimpedance.plants.onedof import InnerLoop, discretize
    >>> phi, gamma = discretize(*InnerLoop("ideal").state_space(), dt=1e-3, steps=2)
    >>> phi[1], gamma[1]  # a double integrator after 2 ms
    (array([[1.   , 0.002],
           [0.   , 1.   ]]), array([2.e-06, 2.e-03]))
    """
    from scipy.linalg import expm  # here: the command line starts without scipy.linalg

    n = a.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a
    aug[:n, n] = b
    one = expm(aug * dt)
    phi = np.empty((steps, n, n))
    gamma = np.empty((steps, n))
    cur = np.eye(n + 1)
    for j in range(steps):
        cur = one @ cur
        phi[j] = cur[:n, :n]
        gamma[j] = cur[:n, n]
    return phi, gamma
