"""Sweeps: grid and Monte Carlo points, resumable runs, atomic files, local == Dask."""

import csv
from pathlib import Path

import pytest

import forceimpedance as fi
from forceimpedance.cli import main
from forceimpedance.sim.rcid import simulate_rcid
from forceimpedance.studies import scenario
from forceimpedance.studies.metrics import scenario_metrics, status_metrics
from forceimpedance.studies.scenario import scenario_dir
from forceimpedance.studies.sweep import run_sweep
from forceimpedance.studies.sweep_spec import load_spec


def write_spec(tmp_path, scenario, body):
    path = tmp_path / "spec.toml"
    path.write_text(f'scenario = "{scenario}"\n' + body)
    return path


GRID = '[parameters]\n"surface.stiffness" = [2e5, 2e6]\n"gains.KF" = [20.0, 40.0]\n'


def read(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_grid_sweep_table_and_resume(tmp_path, short_case2):
    spec = load_spec(write_spec(tmp_path, short_case2, GRID))
    assert len(spec.points) == 4
    out = tmp_path / "out"
    counts = run_sweep(spec, out, workers=1, progress=False)
    assert len(counts.pop("rows")) == 4
    assert counts == {"points": 4, "computed": 4, "reused": 0, "elsewhere": 0, "failed": 0,
                      "unstable": 0}  # fmt: skip
    rows = read(out / "results.csv")
    assert [r["point"] for r in rows] == ["0", "1", "2", "3"]
    assert {r["gains.KF"] for r in rows} == {"20.0", "40.0"}
    assert all(r["status"] == "ok" for r in rows)
    # each row holds the metrics of the scenario run directly with its overrides (floats
    # written with repr: exact)
    for r, point in zip(rows, spec.points, strict=True):
        sc = scenario.load(str(short_case2)).with_overrides([f"{k}={v}" for k, v in point.items()])
        run = sc.build()
        res = simulate_rcid(run)
        direct = {**scenario_metrics(res, run, sc.data["metrics"]), **status_metrics(res)}
        for key, value in direct.items():
            if isinstance(value, str):  # contact_status
                assert r[key] == value, (r["point"], key)
            else:
                assert float(r[key]) == value, (r["point"], key)
    # the stiffer surface or the lower gain: a different run, a different figure
    assert len({r["force_rms_error_N"] for r in rows}) == 4
    assert not list(out.rglob("*.tmp"))  # atomic writes leave nothing half-written
    # interrupt simulation: lose one point's file, rerun: only that point is computed again
    first = read(out / "results.csv")
    victim = sorted((out / "points").glob("00002_*.json"))[0]
    victim.unlink()
    counts = run_sweep(spec, out, workers=1, progress=False)
    assert counts["computed"] == 1 and counts["reused"] == 3
    assert read(out / "results.csv") == first  # deterministic: the same row again


def test_monte_carlo_points_are_seeded(tmp_path, short_case2):
    body = (
        'mode = "monte_carlo"\nsamples = 5\nseed = 3\n[parameters]\n'
        '"surface.stiffness" = {log_uniform = [1e5, 2e6]}\n'
        '"seed" = {integers = [0, 99]}\n'
    )
    a = load_spec(write_spec(tmp_path, short_case2, body)).points
    b = load_spec(write_spec(tmp_path, short_case2, body)).points
    assert a == b and len(a) == 5
    assert all(1e5 <= p["surface.stiffness"] <= 2e6 and 0 <= p["seed"] <= 99 for p in a)


@pytest.mark.parametrize(
    "body, message",
    [
        ('[parameters]\n"surface.hardness" = [1.0]\n', "unknown key 'hardness'"),
        ('[parameters]\n"surface.stiffness" = [-1.0]\n', "surface.stiffness must be > 0, got -1.0"),
        ('mode = "random"\n[parameters]\n"seed" = [1]\n', "mode must be 'grid' or 'monte_carlo'"),
        (
            'mode = "monte_carlo"\nsamples = 2\n[parameters]\n"seed" = [1, 2]\n',
            "monte_carlo parameter 'seed' must be one of",
        ),
        ("colour = 1\n[parameters]\n", "unknown key 'colour'"),
    ],
)
def test_bad_specs(tmp_path, short_case2, body, message):
    with pytest.raises(fi.ParameterError, match=message):
        load_spec(write_spec(tmp_path, short_case2, body))


def test_local_and_dask_tables_are_identical(tmp_path, short_case2):
    distributed = pytest.importorskip("distributed")
    spec = load_spec(write_spec(tmp_path, short_case2, GRID))
    run_sweep(spec, tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:  # fmt: skip
        run_sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    local = Path(tmp_path / "local" / "results.csv").read_bytes()
    assert local == Path(tmp_path / "dask" / "results.csv").read_bytes()


def test_editing_the_scenario_invalidates_stored_points(tmp_path, short_case2):
    spec = load_spec(write_spec(tmp_path, short_case2, GRID))
    out = tmp_path / "out"
    run_sweep(spec, out, workers=1, progress=False)
    short_case2.write_text(short_case2.read_text().replace("seed = 2", "seed = 5"))
    counts = run_sweep(spec, out, workers=1, progress=False)
    assert counts["computed"] == 4 and counts["reused"] == 0


def test_sweep_command_end_to_end(tmp_path, short_case2, capsys):
    """`fic sweep SPEC --out DIR`: a 2-point grid on the shortened case 2, one local worker
    (no process spawning): exit 0, results.csv with both points, one summary figure per
    metric for the first four scores of case 2 in the metrics registry's order
    (plotting.sweep.summary_plots)."""
    spec = write_spec(tmp_path, short_case2, '[parameters]\n"gains.KF" = [20.0, 40.0]\n')
    out = tmp_path / "out"
    args = ["sweep", str(spec), "--out", str(out), "--workers", "1"]
    assert main(args) == 0
    assert "2 points: 2 computed, 0 reused, 0 by another sweep, 0 failed, 0 with unstable" in (
        capsys.readouterr().out
    )
    rows = read(out / "results.csv")
    assert [(r["point"], r["gains.KF"], r["status"]) for r in rows] == [
        ("0", "20.0", "ok"),
        ("1", "40.0", "ok"),
    ]
    first = ("impact_force_peak_N", "force_rms_error_N", "force_rms_error_pct",
             "force_error_max_N")  # mean_desired_force_N is a quantity, not a score
    assert all(m in rows[0] for m in first)
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted(f"sweep_{m}.png" for m in first)
    assert all((out / p).stat().st_size > 5_000 for p in pngs)


def test_a_failing_point_is_an_error_row_and_the_sweep_finishes(tmp_path, short_case2,
                                                                 monkeypatch):  # fmt: skip
    # any exception of one point (here a ZeroDivisionError from a metric at Ke = 2e6), not
    # only the package's own, becomes that point's error row; the other points are stored
    from forceimpedance.studies import sweep

    real = sweep.scenario_metrics

    def metrics(res, run, spec):
        if run.surface.stiffness == 2e6:
            raise ZeroDivisionError("float division by zero")
        return real(res, run, spec)

    monkeypatch.setattr(sweep, "scenario_metrics", metrics)
    spec = load_spec(write_spec(tmp_path, short_case2, GRID))
    counts = run_sweep(spec, tmp_path / "out", workers=1, progress=False)
    assert counts["points"] == 4 and counts["failed"] == 2
    rows = read(tmp_path / "out" / "results.csv")
    bad = [r for r in rows if r["surface.stiffness"] == "2000000.0"]
    assert [r["status"] for r in bad] == ["error: ZeroDivisionError: float division by zero"] * 2
    assert all(r["status"] == "ok" for r in rows if r not in bad)


@pytest.mark.parametrize("content", ["", '{"point": 1, "sta', "{}", "[1, 2]", "\xff\xfe"])
def test_a_corrupted_point_file_is_computed_again(tmp_path, short_case2, content):
    spec = load_spec(write_spec(tmp_path, short_case2, GRID))
    out = tmp_path / "out"
    run_sweep(spec, out, workers=1, progress=False)
    good = read(out / "results.csv")
    victim = sorted((out / "points").glob("00001_*.json"))[0]
    victim.write_bytes(content.encode("latin-1"))
    with pytest.warns(UserWarning, match=r"00001_.*is not a stored point row; computing point 1"):
        counts = run_sweep(spec, out, workers=1, progress=False)
    assert counts["computed"] == 1 and counts["reused"] == 3
    assert read(out / "results.csv") == good
    assert not list(out.rglob("*.tmp"))


def _running(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.slow  # 5 s; the default run has test_sigterm_stops_a_sweep_at_once_...
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_workers_exit_when_the_sweep_is_killed(tmp_path, short_case2):
    # SIGKILL leaves no chance to clean up: the workers notice their parent is gone
    import os
    import signal
    import subprocess
    import sys
    import time

    def children(pid):
        out = []
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                fields = stat.read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(stat.parent.name))
        return out

    spec = write_spec(tmp_path, short_case2, "[parameters]\nseed = " + str(list(range(60))) + "\n")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "forceimpedance.cli", "sweep", str(spec),
                             "--out", str(out), "--workers", "2", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not list((out / "points").glob("*.json")) and time.monotonic() < deadline:
            time.sleep(0.2)
        workers = children(proc.pid)
        assert len(workers) >= 2, "the sweep's workers did not start"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 10
    alive = workers
    while alive and time.monotonic() < deadline:
        time.sleep(0.2)
        alive = [w for w in alive if _running(w)]
    for w in alive:
        os.kill(w, signal.SIGKILL)
    assert not alive, f"workers {alive} outlived the killed sweep by 10 s"


# -- two sweeps on one folder: each point computed once ------------------------------------
SEEDS = "[parameters]\nseed = [0, 1, 2, 3, 4, 5]\n"


@pytest.fixture
def tiny_case2(tmp_path):
    """case2 cut to its first 1.5 s (free space, a few ms a run): the locking tests need
    points, not physics."""
    text = (scenario_dir() / "case2.toml").read_text()
    text = text.replace("duration = 20.0", "duration = 1.5")
    text = text.replace("force_phase = [5.0, 13.0]", "force_phase = [1.0, 1.5]")
    path = tmp_path / "tiny.toml"
    path.write_text(text)
    return path


def test_two_concurrent_sweeps_compute_each_point_once(tmp_path, tiny_case2, monkeypatch):
    # two sweeps of one spec into one folder, at the same time (threads of this process:
    # their claims are separate open files, as those of two processes); every call of
    # run_point is recorded
    import threading

    from forceimpedance.studies import sweep

    calls = []
    real = sweep.run_point

    def counted(scenario, index, point):
        calls.append(index)
        return real(scenario, index, point)

    monkeypatch.setattr(sweep, "run_point", counted)
    spec = load_spec(write_spec(tmp_path, tiny_case2, SEEDS))
    out = tmp_path / "out"
    counts = [None, None]

    def one(k):
        counts[k] = run_sweep(spec, out, workers=1, progress=False)

    threads = [threading.Thread(target=one, args=(k,)) for k in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(60)
    assert sorted(calls) == list(range(6)), calls  # each point once, by one of the two
    a, b = counts
    assert a["computed"] + b["computed"] == 6
    assert (
        a["computed"] + a["reused"] + a["elsewhere"]
        == 6
        == b["computed"] + b["reused"] + b["elsewhere"]
    )
    assert a["rows"] == b["rows"] and all(r["status"] == "ok" for r in a["rows"])
    assert not list((out / "points").glob("*.claim")) and not list(out.rglob("*.tmp"))


def test_a_point_held_by_a_live_sweep_is_waited_for(tmp_path, tiny_case2):
    # another sweep holds point 3: this one computes the rest, waits, and takes the row the
    # other stores instead of computing it again
    import json
    import threading

    from forceimpedance.studies import sweep

    spec = load_spec(write_spec(tmp_path, tiny_case2, SEEDS))
    out = tmp_path / "out"
    (out / "points").mkdir(parents=True)
    base = scenario.load(str(tiny_case2)).data
    target = out / "points" / f"00003_{sweep.point_key(spec.points[3], base)}.json"
    claim = sweep._Claim.take(target.with_suffix(".claim"))
    assert claim is not None
    result = {}
    th = threading.Thread(target=lambda: result.update(run_sweep(spec, out, workers=1,
                                                                 progress=False)))  # fmt: skip
    th.start()
    row = sweep.run_point(str(tiny_case2), 3, spec.points[3])
    while len(list((out / "points").glob("*.json"))) < 5:  # the other five are done
        th.join(0.1)
    assert th.is_alive()  # ... and it waits for point 3
    sweep._atomic_write(target, json.dumps(row))
    claim.release()
    th.join(30)
    assert result["computed"] == 5 and result["elsewhere"] == 1
    assert result["rows"][3] == row


def test_the_claim_of_a_killed_sweep_is_taken_over(tmp_path, tiny_case2):
    # a process that claimed point 0 and was killed (SIGKILL: no clean-up) leaves its claim
    # file with its pid; the kernel dropped its lock, so the next sweep computes the point
    import os
    import signal
    import subprocess
    import sys

    from forceimpedance.studies import sweep

    spec = load_spec(write_spec(tmp_path, tiny_case2, "[parameters]\nseed = [0, 1]\n"))
    out = tmp_path / "out"
    (out / "points").mkdir(parents=True)
    base = scenario.load(str(tiny_case2)).data
    path = out / "points" / f"00000_{sweep.point_key(spec.points[0], base)}.claim"
    holder = subprocess.Popen([sys.executable, "-c", (
        "import fcntl, os, sys, time\n"
        f"fd = os.open({str(path)!r}, os.O_RDWR | os.O_CREAT)\n"
        "fcntl.flock(fd, fcntl.LOCK_EX)\n"
        "os.write(fd, str(os.getpid()).encode())\n"
        "print('held', flush=True)\n"
        "time.sleep(60)\n")], stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        assert sweep._Claim.take(path) is None  # held while it lives
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait(10)
    finally:
        holder.kill()
    assert path.read_text() == str(holder.pid)  # the stale claim, left behind
    counts = run_sweep(spec, out, workers=1, progress=False)
    assert counts["computed"] == 2 and counts["elsewhere"] == 0
    assert not path.exists()


@pytest.mark.slow
def test_two_sweep_processes_on_one_folder(tmp_path, short_case2):
    # two fic sweep processes on one --out, the second started while the first runs: each
    # point is computed by one of them, and the table is complete
    import subprocess
    import sys
    import time

    spec = write_spec(tmp_path, short_case2, "[parameters]\nseed = " + str(list(range(30))) + "\n")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "forceimpedance.cli", "sweep", str(spec), "--out", str(out),
           "--workers", "1"]  # fmt: skip
    first = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list((out / "points").glob("*.json")) and time.monotonic() < deadline:
        time.sleep(0.05)
    second = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    texts = [p.communicate(timeout=300)[0] for p in (first, second)]
    assert [p.returncode for p in (first, second)] == [0, 0]
    computed = [int(t.split(" computed")[0].rsplit(" ", 1)[-1]) for t in texts]
    assert sum(computed) == 30 and min(computed) > 0, texts
    rows = read(out / "results.csv")
    assert [r["point"] for r in rows] == [str(i) for i in range(30)]
    assert all(r["status"] == "ok" for r in rows)


def test_a_relative_scenario_path_is_found_from_the_specs_folder(tmp_path, short_case2, capsys,
                                                                  monkeypatch):  # fmt: skip
    """`scenario = "short.toml"` (or "sub/../short.toml", or a bare file name beside the
    spec) is the file beside the spec, whatever the current folder; a registered name stays
    a name even when a file of that name sits beside the spec; the provenance records the
    resolved path."""
    import json

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the current folder has no short.toml
    (tmp_path / "sub").mkdir()
    for text in ("short.toml", "sub/../short.toml", "./short.toml"):
        spec = load_spec(write_spec(tmp_path, text, '[parameters]\n"gains.KF" = [20.0]\n'))
        assert Path(spec.scenario).is_absolute()
        assert Path(spec.scenario).resolve() == short_case2.resolve()
    # a file in the current folder of the same name is not the one used
    (elsewhere / "short.toml").write_text("this is not TOML [")
    assert Path(load_spec(tmp_path / "spec.toml").scenario).resolve() == short_case2.resolve()
    # a bare name that is a file beside the spec (no .toml), a registered name
    (tmp_path / "mine").write_text(short_case2.read_text())
    spec = load_spec(write_spec(tmp_path, "mine", '[parameters]\n"gains.KF" = [20.0]\n'))
    assert spec.scenario == str(tmp_path / "mine")
    (tmp_path / "case1").write_text("not a scenario")
    assert load_spec(write_spec(tmp_path, "case1", '[parameters]\n"seed" = [1]\n')).scenario \
        == "case1"  # fmt: skip
    with pytest.raises(fi.ParameterError, match="unknown scenario 'nothing' in .*registered"):
        load_spec(write_spec(tmp_path, "nothing", '[parameters]\n"seed" = [1]\n'))
    with pytest.raises(fi.ParameterError, match="does not exist"):
        load_spec(write_spec(tmp_path, "missing.toml", '[parameters]\n"seed" = [1]\n'))
    # the command, run from another folder, and its provenance
    spec = write_spec(tmp_path, "short.toml", '[parameters]\n"gains.KF" = [20.0]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "-q"]) == 0
    record = json.loads((out / "provenance.json").read_text())
    assert record["sweep_spec"]["scenario"] == str(short_case2)
    assert [s["source"] for s in record["scenarios"].values()] == [str(short_case2)]


SLOW_POINTS = """
import time
from forceimpedance.studies import sweep

real = sweep.run_point


def run_point(scenario, index, point):
    if index >= 2:  # points 2 and up: a long run (a minute)
        time.sleep(60)
    return real(scenario, index, point)
"""

# the sweep's command line with its run_point slowed down (a module the spawned workers import
# by name: they unpickle the function from there)
SLOW_SWEEP = """
import sys
import slowpoints
from forceimpedance.studies import sweep
from forceimpedance.cli import main

sweep.run_point = slowpoints.run_point
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow  # 4.9 s; SIGTERM of a run's command: test_attack.py in the default run
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_sigterm_stops_a_sweep_at_once_and_it_resumes(tmp_path, short_case2):
    """SIGTERM while two local workers run long points: exit 143 with one line within
    seconds (the sweep used to wait for the points in flight, a minute here), the workers
    gone, no claim or staging folder left, the stored rows reused by the rerun."""
    import os
    import signal
    import subprocess
    import sys
    import time

    def descendants(pid):
        found, todo = [], [pid]
        while todo:
            parent = todo.pop()
            for stat in Path("/proc").glob("[0-9]*/stat"):
                try:
                    fields = stat.read_text().rsplit(")", 1)[1].split()
                except OSError:
                    continue
                if int(fields[1]) == parent:
                    found.append(int(stat.parent.name))
                    todo.append(found[-1])
        return found

    (tmp_path / "slowpoints.py").write_text(SLOW_POINTS)
    spec = write_spec(tmp_path, short_case2, "[parameters]\nseed = [0, 1, 2, 3, 4, 5]\n")
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(tmp_path), *filter(None, [os.environ.get("PYTHONPATH")])])}  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-c", SLOW_SWEEP, "sweep", str(spec), "--out",
                             str(out), "--workers", "2"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "points").glob("*.json"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)  # points 2 and 3 in the workers
        kids = descendants(proc.pid)
        assert len(list((out / "points").glob("*.claim"))) == 4, "the points did not start"
        start = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
        took = time.monotonic() - start
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 143
    assert err.decode().splitlines() == ["fic: interrupted (SIGTERM)"]
    assert took < 10.0, f"the sweep took {took:.1f} s to stop"
    deadline = time.monotonic() + 10
    while (alive := [k for k in kids if _running(k)]) and time.monotonic() < deadline:
        time.sleep(0.1)
    for k in alive:
        os.kill(k, signal.SIGKILL)
    assert not alive, f"processes {alive} outlived the sweep"
    assert sorted(p.name[:5] for p in (out / "points").iterdir()) == ["00000", "00001"]
    assert not list(out.glob(".fic-partial*")) and not (out / "results.csv").exists()
    # the rerun reuses the stored rows and computes the rest
    counts = run_sweep(load_spec(spec), out, workers=1, progress=False)
    assert (counts["reused"], counts["computed"]) == (2, 4)
    assert [r["status"] for r in counts["rows"]] == ["ok"] * 6
