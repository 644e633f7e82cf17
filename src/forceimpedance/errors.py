"""Exception and warning hierarchy of forceimpedance.

Every error the library raises on purpose derives from :class:`ForceImpedanceError`,
so the command line can turn it into a one-line message without a traceback.
"""


class ForceImpedanceError(Exception):
    """Base class of every error raised on purpose by forceimpedance."""


class ParameterError(ForceImpedanceError, ValueError):
    """A parameter is out of its allowed range; the message names it and its value."""


class SimulationError(ForceImpedanceError, RuntimeError):
    """A simulation could not go on (non-finite state, physical limit exceeded)."""


class EnvironmentProblem(ForceImpedanceError, RuntimeError):
    """A library refused the process's environment while loading (a bad ``NUMBA_*``
    variable when the kernels first run, ``MPLBACKEND`` when figures are drawn): bad
    input (the command line's exit status 2), not a bug."""


class StabilityWarning(UserWarning):
    """A gain lies beyond a stability bound predicted by the analysis."""


class UnstableContactWarning(StabilityWarning):
    """A run's recorded contact force shows a sustained oscillation or growth, or the
    contact was lost while the task meant it (its ``result.contact_status`` is not
    ``"ok"``; a decaying oscillation is ok)."""


class StabilityError(ForceImpedanceError, RuntimeError):
    """A configuration the analysis predicts unstable, refused (strict checking) instead of
    warned about; the command line exits with status 3."""
