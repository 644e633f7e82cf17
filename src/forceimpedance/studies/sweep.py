"""Parameter sweeps over scenarios: a grid or Monte Carlo draws, run on all local cores or on
a Dask cluster, one tidy CSV row per run, resumable, every file written atomically.

Spec (TOML)::

    scenario = "case2"           # registered name or a scenario file
    mode = "grid"                # or "monte_carlo"
    samples = 50                 # monte_carlo: number of draws
    seed = 7                     # monte_carlo: seed of the draws
    [parameters]                 # dotted scenario keys
    "surface.stiffness" = [2e5, 2e6, 2e7]               # grid: the values
    "gains.KF" = {log_uniform = [5.0, 60.0]}            # monte_carlo: a distribution
    "seed" = {integers = [0, 1000]}                     # (uniform, log_uniform, integers)

Each point's row is written to ``points/NNNNN_<hash>.json`` as soon as it is done (write to a
temporary file, then rename), so an interrupted sweep loses nothing and a rerun computes
only the missing points; ``results.csv`` is assembled (also atomically) at the end.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import multiprocessing
import os
import sys
import threading
import time
import uuid
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from forceimpedance.errors import ForceImpedanceError, ParameterError
from forceimpedance.sim.rcid import simulate_rcid
from forceimpedance.studies import loader
from forceimpedance.studies.metrics import scenario_metrics
from forceimpedance.studies.scenario import load

SPEC_KEYS = {"scenario", "mode", "samples", "seed", "parameters"}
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


def _literal(value) -> str:
    """A value as a TOML literal for ``--set``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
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
        points = [
            dict(zip(names, combo, strict=True)) for combo in itertools.product(*params.values())
        ]
    elif mode == "monte_carlo":
        samples = loader.integer("samples", data.get("samples", 0), minimum=1)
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
    spec = SweepSpec(loader.string("scenario", data["scenario"]), points, names)
    # validate every override once, before anything runs
    base = load(spec.scenario)
    for point in spec.points:
        base.with_overrides([f"{k}={_literal(v)}" for k, v in point.items()])
    return spec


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


def run_point(scenario: str, index: int, point: dict) -> dict:
    """Run one point; a failing run (divergence, bad value) is a row with its error.

    Parameters
    ----------
    scenario : str
        The scenario (registered name or file).
    index : int
        The point's index (the row's ``point``).
    point : dict
        Dotted key to value, applied as ``--set`` overrides.

    Returns
    -------
    dict
        ``point``, the parameters, the scenario's metrics
        (:func:`~forceimpedance.studies.metrics.scenario_metrics`) and ``status``
        (``"ok"`` or ``"error: ..."``).
    """
    row = {"point": index, **point}
    try:
        sc = load(scenario).with_overrides([f"{k}={_literal(v)}" for k, v in point.items()])
        run = sc.build()
        res = simulate_rcid(run)
        row.update(scenario_metrics(res, run, sc.data.get("metrics", {})))
        row["status"] = "ok"
    except ForceImpedanceError as exc:
        row["status"] = f"error: {exc}"
    except Exception as exc:  # noqa: BLE001 - one failing point must not end the sweep
        row["status"] = f"error: {type(exc).__name__}: {exc}"
    return row


def _follow_parent(parent: int) -> None:
    """In a worker process: exit when the sweep's main process is gone (killed, even by
    SIGKILL), instead of running on with the pipes held."""

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _atomic_write(path: Path, text: str) -> None:
    # a temporary name of this process's own: two sweeps on one folder never share one
    tmp = path.with_name(f"{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _stored_row(path: Path, index: int) -> dict | None:
    """The row stored for point ``index``, or None when the file is missing or unreadable
    (truncated, empty, not a row of this point): then the point is computed again."""
    if not path.exists():
        return None
    try:
        row = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        row = None
    if not isinstance(row, dict) or row.get("point") != index or "status" not in row:
        warnings.warn(f"{path.name} is not a stored point row; computing point {index} again",
                      stacklevel=3)  # fmt: skip
        return None
    return row


def _progress(done: int, total: int, stream=sys.stderr) -> None:
    width = 30
    filled = int(width * done / max(total, 1))
    stream.write(f"\rsweep [{'#' * filled}{'.' * (width - filled)}] {done}/{total}")
    if done == total:
        stream.write("\n")
    stream.flush()


def run_sweep(spec: SweepSpec, out: str | Path, workers: int | None = None,
              scheduler: str | None = None, progress: bool = True) -> dict:  # fmt: skip
    """Run the missing points, write ``results.csv``.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    out : str or Path
        Output folder: ``points/`` (one JSON file per finished point) and
        ``results.csv``; points already there are reused, not run again.
    workers : int, optional
        Local worker processes (default: one per core; 1: in this process).
    scheduler : str, optional
        Address of a Dask scheduler to run the points on instead (needs the
        ``distributed`` extra).
    progress : bool
        Draw a progress bar on stderr.

    Returns
    -------
    dict
        Counts ``points``, ``computed``, ``reused``, ``failed`` and the ``rows``.

    Raises
    ------
    ParameterError
        If ``scheduler`` is given without dask installed.
    """
    out = Path(out)
    pts_dir = out / "points"
    pts_dir.mkdir(parents=True, exist_ok=True)
    base = load(spec.scenario).data
    files = [pts_dir / f"{i:05d}_{point_key(p, base)}.json" for i, p in enumerate(spec.points)]
    stored = {i: _stored_row(f, i) for i, f in enumerate(files)}
    todo = [(i, p) for i, p in enumerate(spec.points) if stored[i] is None]
    reused = len(spec.points) - len(todo)
    done = reused
    if progress:
        _progress(done, len(spec.points))

    def store(row):
        nonlocal done
        stored[row["point"]] = row
        _atomic_write(files[row["point"]], json.dumps(row))
        done += 1
        if progress:
            _progress(done, len(spec.points))

    if todo and scheduler:
        try:
            from distributed import Client
            from distributed import as_completed as dask_completed
        except ImportError:
            raise ParameterError("--scheduler needs the 'distributed' extra (dask)") from None
        try:
            client = Client(scheduler)
        except (ValueError, TypeError, OSError) as exc:
            raise ParameterError(f"--scheduler {scheduler!r}: {exc}") from None
        with client:
            futures = [client.submit(run_point, spec.scenario, i, p, pure=False) for i, p in todo]
            for fut in dask_completed(futures):
                store(fut.result())
    elif todo:
        n = workers or os.cpu_count() or 1
        if n == 1:
            for i, p in todo:
                store(run_point(spec.scenario, i, p))
        else:
            # spawned, not forked: a fork after numba's OpenMP threads have started (the RCID
            # runs in a parallel kernel) can leave the child's thread pool unusable
            ctx = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_follow_parent,
                                     initargs=(os.getpid(),)) as pool:  # fmt: skip
                futures = [pool.submit(run_point, spec.scenario, i, p) for i, p in todo]
                for fut in as_completed(futures):
                    store(fut.result())
    rows = [stored[i] for i in range(len(files))]
    write_table(rows, spec.names, out / "results.csv")
    return {"points": len(spec.points), "computed": len(todo), "reused": reused,
            "failed": sum(1 for r in rows if r["status"] != "ok"), "rows": rows}  # fmt: skip


def write_table(rows: list[dict], names: list[str], path: Path) -> None:
    """One row per point: the point index, its parameters, the metrics, the status.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`run_point`.
    names : list of str
        The swept keys.
    path : Path
        The CSV file (written atomically).
    """
    metric_names = sorted({k for r in rows for k in r} - set(names) - {"point", "status"})
    header = ["point", *names, *metric_names, "status"]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    for r in rows:
        w.writerow([_cell(r.get(h, "")) for h in header])
    _atomic_write(path, buf.getvalue())


def _cell(v):
    if isinstance(v, float):
        return repr(v)
    return v
