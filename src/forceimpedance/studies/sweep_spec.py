"""Sweep specs: a TOML file naming a scenario and the parameters to vary, read into the
points of a grid or of a seeded Monte Carlo draw, every point validated against its
scenario before anything runs (the format: :mod:`forceimpedance.studies.sweep`)."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from forceimpedance.errors import ParameterError
from forceimpedance.studies import loader
from forceimpedance.studies.scenario import load

SPEC_KEYS = {"scenario", "mode", "samples", "seed", "parameters"}
#: Points of one sweep at most: each is a run of seconds to minutes (1e5 is days of CPU); the
#: points and their validation are held in memory before anything runs.
MAX_POINTS = 100_000
DISTRIBUTIONS = ("uniform", "log_uniform", "integers")


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (:func:`load_spec`).

    Parameters
    ----------
    scenario : str
        The scenario every point modifies (registered name or file).
    points : list of dict
        One dict per run: dotted scenario key (``"surface.stiffness"``) to value.
    names : list of str
        The swept keys, in spec order (the columns of ``results.csv``).
    """

    scenario: str
    points: list[dict]
    names: list[str]


def literal(value) -> str:
    """A value as a TOML literal for ``--set``.

    Parameters
    ----------
    value : bool, int, float or str
        A point's value [the swept key's unit].

    Returns
    -------
    str
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(literal(v) for v in value) + "]"
    raise ParameterError(f"unsupported parameter value {value!r}")


def load_spec(path: str | Path) -> SweepSpec:
    """A sweep spec (TOML file, format in the module docstring), every point validated
    against its scenario before anything runs.

    Parameters
    ----------
    path : str or Path
        The spec's TOML file.

    Returns
    -------
    SweepSpec
        The points of the grid (every combination) or the Monte Carlo draws (seeded).

    Raises
    ------
    ParameterError
        If the file is invalid, a key or distribution unknown, bounds out of order, or a
        point gives a value its scenario rejects.
    """
    if not str(path).strip():  # Path("") would be the current folder
        raise ParameterError(f"sweep spec must be a TOML file, got {str(path)!r}")
    data, path = loader.read(Path(path), "sweep spec")
    loader.check_keys(data, SPEC_KEYS, path)
    if "scenario" not in data:
        raise ParameterError(f"{path} must name a scenario")
    params = data.get("parameters", {})
    if not isinstance(params, dict):
        raise ParameterError(f"parameters in {path} must be a table, got {params!r}")
    if not params:
        raise ParameterError(f"{path} has no [parameters] to sweep")
    names = list(params)
    mode = data.get("mode", "grid")
    if mode == "grid":
        for name, values in params.items():
            if not isinstance(values, list) or not values:
                raise ParameterError(f"grid parameter {name!r} must be a non-empty list of values")
        count = math.prod(len(values) for values in params.values())
        if count > MAX_POINTS:
            sizes = " x ".join(str(len(values)) for values in params.values())
            raise ParameterError(f"the grid in {path} has {count} points ({sizes}), more "
                                 f"than the {MAX_POINTS} a sweep may have (each point is a "
                                 "run)")  # fmt: skip
        points = [
            dict(zip(names, combo, strict=True)) for combo in itertools.product(*params.values())
        ]
    elif mode == "monte_carlo":
        samples = loader.integer("samples", data.get("samples", 0), minimum=1)
        if samples > MAX_POINTS:
            raise ParameterError(f"samples must be an integer in 1..{MAX_POINTS} (each draw is "
                                 f"a run), got {samples!r}")  # fmt: skip
        rng = np.random.default_rng(loader.integer("seed", data.get("seed", 0), minimum=0))
        columns = {}
        for name, dist in params.items():
            if (
                not isinstance(dist, dict)
                or len(dist) != 1
                or next(iter(dist)) not in DISTRIBUTIONS
            ):
                raise ParameterError(
                    f"monte_carlo parameter {name!r} must be one of "
                    f"{{{', '.join(f'{d} = [low, high]' for d in DISTRIBUTIONS)}}}, got {dist!r}"
                )
            kind, bounds = next(iter(dist.items()))
            where = f"parameters.{name}.{kind}"
            low, high = _bounds(where, bounds, integers=kind == "integers")
            if kind == "uniform":
                columns[name] = [float(x) for x in rng.uniform(low, high, samples)]
            elif kind == "log_uniform":
                if low <= 0 or high <= 0:
                    raise ParameterError(f"log_uniform bounds of {name!r} must be > 0")
                columns[name] = [
                    float(x) for x in np.exp(rng.uniform(math.log(low), math.log(high), samples))
                ]
            else:
                columns[name] = [int(x) for x in rng.integers(low, high, samples, endpoint=True)]
        points = [{n: columns[n][i] for n in names} for i in range(samples)]
    else:
        raise ParameterError(f"mode must be 'grid' or 'monte_carlo', got {mode!r}")
    scenario = _scenario_of(loader.string("scenario", data["scenario"]), Path(path))
    spec = SweepSpec(scenario, points, names)
    # validate every override once, before anything runs
    base = load(spec.scenario)
    for point in spec.points:
        base.with_overrides([f"{k}={literal(v)}" for k, v in point.items()])
    return spec


def _scenario_of(text: str, spec_path: Path) -> str:
    """The spec's ``scenario`` value as :func:`load` takes it: a registered name stays a
    name; a file (a value ending in ``.toml`` or naming a folder, or the name of a file
    beside the spec) is found relative to the spec file's folder, not the current one, and
    returned as an absolute path (local and Dask workers read it from any folder)."""
    if not text.strip():
        raise ParameterError(f"scenario in {spec_path} must be a registered scenario name or "
                             f"a TOML file, got {text!r}")  # fmt: skip
    file = Path(text)
    registered = loader.shipped("scenario")
    path_like = file.suffix == ".toml" or any(sep and sep in text for sep in (os.sep, os.altsep))
    if not path_like and text in registered:
        return text
    if not file.is_absolute():
        file = spec_path.parent / file
    if path_like or file.exists():
        return os.path.abspath(file)
    raise ParameterError(f"unknown scenario {text!r} in {spec_path}; registered: "
                         f"{', '.join(registered)} (or a TOML file, relative to the spec's "
                         "folder)")  # fmt: skip


def _bounds(where: str, bounds, integers: bool) -> tuple:
    """(low, high) of a Monte Carlo distribution, low <= high."""
    if not isinstance(bounds, list) or len(bounds) != 2:
        raise ParameterError(f"{where} must be [low, high], got {bounds!r}")
    read = loader.integer if integers else loader.number
    low, high = read(f"{where}[0]", bounds[0]), read(f"{where}[1]", bounds[1])
    if low > high:
        raise ParameterError(f"{where} must have low <= high, got [{low!r}, {high!r}]")
    return low, high


def point_key(point: dict, scenario_data: dict | None = None) -> str:
    """Hash of a point and of the scenario it modifies: editing the scenario invalidates the
    stored results instead of reusing them silently.

    Parameters
    ----------
    point : dict
        Dotted key to value.
    scenario_data : dict, optional
        The scenario's TOML data.

    Returns
    -------
    str
        10 hexadecimal digits (SHA-256 of both, as sorted JSON).
    """
    text = json.dumps([point, scenario_data], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:10]
