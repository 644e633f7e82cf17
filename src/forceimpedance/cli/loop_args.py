"""The one-axis sampled loop as the analysis commands read it from their arguments."""

from __future__ import annotations

from forceimpedance import _validate as v
from forceimpedance.cli._common import inner_loop

#: the plants of the one-axis sampled loop (analysis.loop_model.PLANTS; a test checks they
#: agree, the parser must not import the analysis to read them)
LOOP_PLANTS = ("1dof", "rcid")


def _rate(args, rate_name: str, dt_name: str | None, default_dt: float) -> float:
    """A period [s] from a ``--*-rate`` option [Hz] (or its ``--*-dt`` twin [s])."""
    rate = getattr(args, rate_name, None)
    dt = getattr(args, dt_name, None) if dt_name else None
    if rate is not None and dt is not None:
        flag = rate_name.replace("_", "-")
        raise v.ParameterError(f"give --{flag} or --{dt_name.replace('_', '-')}, not both")
    if rate is not None:  # the range of v.PERIOD_RANGE, in Hz, one message for any value
        low, high = (1.0 / p for p in reversed(v.PERIOD_RANGE))
        flag = rate_name.replace("_", "-")
        hz = v.finite(flag, rate)
        if not low <= hz <= high:
            raise v.ParameterError(f"{flag} must be in [{low:g}, {high:g}] Hz (a sampled "
                                   f"control loop runs at 1 Hz to 1 MHz), got {hz!r}")  # fmt: skip
        return 1.0 / hz
    return default_dt if dt is None else dt


def loop_model(args, dt_options: bool = False):
    """The :class:`~forceimpedance.analysis.loop_model.LoopModel` of the ``--plant``, rate,
    inner-loop and delay options."""
    from forceimpedance.analysis.loop_model import LoopModel

    given_plant, model = getattr(args, "plant", None), getattr(args, "model", None)
    # --model (fic design) and --plant name the same choice: gaa is the 1dof plant's model
    model_plant = {"gaa": "1dof", "rcid": "rcid"}.get(model)
    if given_plant is not None and model_plant is not None and given_plant != model_plant:
        raise v.ParameterError(f"--model {model} contradicts --plant {given_plant} (--model "
                               f"{model} is --plant {model_plant}: give one of them)")  # fmt: skip
    plant = given_plant or model_plant or "1dof"
    tc = _rate(args, "controller_rate", "controller_dt" if dt_options else None, 2e-3)
    ti = _rate(args, "inner_rate", "inner_dt" if dt_options else None, 1e-3)
    inner = inner_loop(args)
    if plant == "rcid" and inner.kind != "ideal":
        raise v.ParameterError(
            f"--inner-loop {inner.kind} applies to --plant 1dof; the RCID model has its own "
            "inner loop (actuators, force feedforward, reference filter, observer)"
        )
    return LoopModel.for_plant(plant, tc, ti, inner, args.delay)
