"""Results written all or none: the staging behind every command that writes into --out (one
commit step, rolled back on failure, signals held), symbolic links in --out replaced and
never written through, compare --doc committed with --out, staging folders judged by their
owner's lock, and a sweep that survives a worker killed outright."""

import contextlib
import errno
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from forceimpedance.cli import main
from forceimpedance.cli._common import LOCK, PARTIAL, staged
from forceimpedance.studies.scenario import load
from forceimpedance.studies.sweep import run_sweep
from forceimpedance.studies.sweep_spec import load_spec, point_key

from .conftest import TINY_SUITE

fcntl = pytest.importorskip("fcntl")

RUN = ["run", "case1", "--set", "duration=0.1", "--set", 'metrics.kind="generic"', "--every",
       "10", "-q"]  # fmt: skip


def snapshot(folder: Path) -> dict:
    """Every entry under ``folder``: a file's bytes, a link's target, a folder's marker."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = str(p.relative_to(folder))
        if p.is_symlink():
            out[rel] = ("link", os.readlink(p))
        elif p.is_dir():
            out[rel] = ("folder",)
        else:
            out[rel] = p.read_bytes()
    return out


def write_all(stage, names, text):
    for name in names:
        path = stage.path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"{text} {name}")


def fail_once(monkeypatch, target: Path, exc: OSError):
    """Make the first os.rename or os.replace onto ``target`` fail with ``exc``."""
    real = {"rename": os.rename, "replace": os.replace}
    left = [1]

    def make(name):
        def move(src, dst, *a, **k):
            if left and Path(dst) == target:
                left.pop()
                raise exc
            return real[name](src, dst, *a, **k)
        return move

    for name in real:
        monkeypatch.setattr(os, name, make(name))


def on_move(monkeypatch, hook):
    """Call ``hook(src, dst)`` before every os.rename and os.replace."""
    for name in ("rename", "replace"):
        real = getattr(os, name)

        def move(src, dst, *a, _real=real, **k):
            hook(src, dst)
            return _real(src, dst, *a, **k)

        monkeypatch.setattr(os, name, move)


# -- one commit step, rolled back ----------------------------------------------------------
def test_a_folder_where_a_result_file_goes_leaves_out_as_it_was(tmp_path, capsys):
    """fic run into a folder whose case1.png is now a folder: exit 2, one line naming it,
    and the earlier run's CSV, metrics and provenance untouched (the new CSV used to be
    moved in beside the old metrics before the PNG failed)."""
    out = tmp_path / "D"
    assert main([*RUN, "--out", str(out)]) == 0
    (out / "case1.png").unlink()
    (out / "case1.png").mkdir()
    before = snapshot(out)
    capsys.readouterr()
    assert main([*RUN[:3], "duration=0.3", *RUN[4:], "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"fic: error: --out cannot take the results: '{out}/case1.png' is a folder "
                   f"where the run writes a file ('{out}' was left as it was)"]  # fmt: skip
    assert snapshot(out) == before


def test_a_failure_while_moving_in_puts_the_earlier_files_back(tmp_path, monkeypatch):
    """The third of four moves fails (a full disk, an I/O error): the two files already
    moved in are taken out again and the earlier ones put back; one line names --out."""
    from forceimpedance.errors import ParameterError

    out = tmp_path / "out"
    names = ["a.csv", "b.png", "figures/c.png", "provenance.json"]
    with staged(out) as stage:
        write_all(stage, names, "old")
    (out / "mine.txt").write_text("the user's")
    before = snapshot(out)
    fail_once(monkeypatch, out / "figures" / "c.png", OSError(errno.EIO, "I/O error"))
    with pytest.raises(ParameterError, match=r"could not be moved in \(I/O error\); it was left "
                                             r"as it was"):  # fmt: skip
        with staged(out) as stage:
            write_all(stage, names, "new")
    assert snapshot(out) == before
    assert not list(out.glob(PARTIAL + "*"))  # the staging folder is gone


def test_a_new_subfolder_is_removed_again_on_rollback(tmp_path, monkeypatch):
    from forceimpedance.errors import ParameterError

    out = tmp_path / "out"
    out.mkdir()
    (out / "page.md").write_text("old page")
    fail_once(monkeypatch, out / "page.md", OSError(errno.ENOSPC, "No space left on device"))
    with pytest.raises(ParameterError, match="No space left on device"):
        with staged(out) as stage:
            write_all(stage, ["figures/a.png", "page.md"], "new")
    assert snapshot(out) == {"page.md": b"old page"}


def test_ctrl_c_during_the_moves_is_held_until_they_are_done(tmp_path, monkeypatch):
    """SIGINT (and SIGTERM, SIGHUP) while the files are moved in: the result is moved in
    whole, then the interrupt arrives (it used to stop the moves half way: 4 new files
    beside 4 old ones)."""
    out = tmp_path / "out"
    names = [f"f{i}.csv" for i in range(8)]
    with staged(out) as stage:
        write_all(stage, names, "old")
    sent = []

    def signal_on_first_move(src, dst):
        if Path(dst).parent == out and not sent:
            sent.append(dst)
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # a handler that could run would have run by now

    on_move(monkeypatch, signal_on_first_move)
    with pytest.raises(KeyboardInterrupt):
        with staged(out) as stage:
            write_all(stage, names, "new")
    assert sent
    assert {n: (out / n).read_text() for n in names} == {n: f"new {n}" for n in names}
    assert not list(out.glob(PARTIAL + "*"))
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_a_sigterm_handled_elsewhere_is_delivered_after_the_moves(tmp_path, monkeypatch):
    out = tmp_path / "out"
    got = []
    previous = signal.signal(signal.SIGTERM, lambda s, f: got.append(sorted(
        p.name for p in out.iterdir() if not p.name.startswith("."))))
    try:
        def signal_on_a(src, dst):
            if not got and Path(dst) == out / "a":
                os.kill(os.getpid(), signal.SIGTERM)

        on_move(monkeypatch, signal_on_a)
        with staged(out) as stage:
            write_all(stage, ["a", "b", "c"], "new")
        time.sleep(0.05)
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert got == [["a", "b", "c"]]  # the handler ran once, after all three were in


# -- symbolic links in --out are replaced, never written through --------------------------
def test_a_link_in_out_is_replaced_not_written_through(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep me")
    (tmp_path / "victims").mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "provenance.json").symlink_to(victim)
    (out / "figures").symlink_to(tmp_path / "victims")
    with staged(out) as stage:
        write_all(stage, ["provenance.json", "figures/a.png"], "new")
    assert victim.read_text() == "keep me" and not list((tmp_path / "victims").iterdir())
    assert not (out / "provenance.json").is_symlink() and not (out / "figures").is_symlink()
    assert (out / "figures" / "a.png").read_text() == "new figures/a.png"
    assert stage.replaced == 1


def sweep_spec(tmp_path, scenario, values):
    path = tmp_path / "spec.toml"
    path.write_text(f'scenario = "{scenario}"\n[parameters]\n"gains.KF" = {values}\n')
    return path


def test_a_sweep_never_writes_through_links_planted_in_out(tmp_path, short_case2, capsys):
    """provenance.json, a summary plot, a point's row and its claim planted as links to a
    victim file: the sweep replaces them (it used to overwrite or truncate the victim)."""
    victim = tmp_path / "victim"
    victim.write_text("keep me")
    spec_path = sweep_spec(tmp_path, short_case2, "[20.0, 40.0]")
    spec = load_spec(spec_path)
    out = tmp_path / "OUT"
    (out / "points").mkdir(parents=True)
    base = load(spec.scenario).data
    stem = [f"{i:05d}_{point_key(p, base)}" for i, p in enumerate(spec.points)]
    links = [out / "provenance.json", out / "sweep_force_error_max_N.png", out / "results.csv",
             out / "points" / f"{stem[0]}.claim", out / "points" / f"{stem[1]}.json"]
    for link in links:
        link.symlink_to(victim)
    assert main(["sweep", str(spec_path), "--out", str(out), "--workers", "1", "-q"]) == 0
    assert victim.read_text() == "keep me"
    for link in links[:3]:
        assert link.is_file() and not link.is_symlink()
    assert not links[3].exists()  # the claim, removed once the row is stored
    assert not links[4].is_symlink() and '"point": 1' in links[4].read_text()
    capsys.readouterr()


def test_a_sweep_refuses_a_points_folder_that_is_a_link(tmp_path, short_case2, capsys):
    (tmp_path / "elsewhere").mkdir()
    out = tmp_path / "OUT"
    out.mkdir()
    (out / "points").symlink_to(tmp_path / "elsewhere")
    spec_path = sweep_spec(tmp_path, short_case2, "[20.0]")
    assert main(["sweep", str(spec_path), "--out", str(out), "--workers", "1"]) == 2
    assert "points/" in capsys.readouterr().err
    assert not list((tmp_path / "elsewhere").iterdir())


def test_compare_doc_is_not_written_through_a_planted_partial_name(tmp_path, capsys):
    """The doc is staged under an unpredictable name: a link planted at the old fixed one
    (.NAME.fic-partial) is not written through; a link at the doc itself is replaced."""
    suite = tmp_path / "suite.toml"
    suite.write_text(TINY_SUITE)
    victim = tmp_path / "victim"
    victim.write_text("keep me")
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / ".table.md.fic-partial").symlink_to(victim)
    (docs / "table.md").symlink_to(victim)
    assert main(["compare", "--suite", str(suite), "--controllers", "force_impedance",
                 "--out", str(tmp_path / "C"), "--doc", str(docs / "table.md"), "-q"]) == 0
    assert victim.read_text() == "keep me"
    assert not (docs / "table.md").is_symlink()
    assert "| force_impedance | ok |" in (docs / "table.md").read_text()
    assert sorted(p.name for p in docs.iterdir()) == [".table.md.fic-partial", "table.md"]
    capsys.readouterr()


# -- compare --doc: with --out, all or none -----------------------------------------------
@pytest.mark.skipif(not Path("/proc/version").is_file(), reason="needs Linux's /proc")
def test_a_doc_the_system_refuses_is_refused_before_the_run(tmp_path, capsys):
    """--doc /proc/version: the folder passes a permission check (for root) but takes no
    file; refused before the suite runs, --out not made (it used to hold the whole result
    and the command exit 2 after it, naming /proc/.version.fic-partial)."""
    out = tmp_path / "C"
    assert main(["compare", "--quick", "--controllers", "force_impedance", "--out", str(out),
                 "--doc", "/proc/version"]) == 2  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: --doc must be a file in a folder "
                                               "that exists and you may write in, got "
                                               "'/proc/version'")  # fmt: skip
    assert not out.exists()


def test_a_doc_that_cannot_be_written_leaves_out_and_the_doc_as_they_were(
        tmp_path, monkeypatch, capsys):  # fmt: skip
    """A full disk while the doc is written: exit 2, one line naming --doc, --out keeps the
    earlier result, the doc its earlier text, and no partial file is left beside it."""
    import io

    suite = tmp_path / "suite.toml"
    suite.write_text(TINY_SUITE)
    out, docs = tmp_path / "C", tmp_path / "docs"
    docs.mkdir()
    argv = ["compare", "--suite", str(suite), "--controllers", "force_impedance", "--out",
            str(out), "--doc", str(docs / "table.md"), "-q"]  # fmt: skip
    assert main(argv) == 0
    before, doc_before = snapshot(out), snapshot(docs)
    real_open = io.open

    class Full(io.StringIO):
        def write(self, text):
            raise OSError(errno.ENOSPC, "No space left on device")

    def full_open(file, mode="r", *a, **k):
        name = os.readlink(f"/proc/self/fd/{file}") if isinstance(file, int) else str(file)
        if "w" in mode and Path(name).parent == docs:
            real_open(file, mode, *a, **k).close()  # created (empty), as a full disk does
            return Full()
        return real_open(file, mode, *a, **k)

    monkeypatch.setattr(io, "open", full_open)
    monkeypatch.setattr("builtins.open", full_open)
    capsys.readouterr()
    assert main(argv) == 2
    monkeypatch.undo()
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"fic: error: --doc '{docs}/table.md' could not be written (No space left "
                   "on device)"]  # fmt: skip
    assert snapshot(out) == before
    assert snapshot(docs) == doc_before


# -- staging folders: removed only when their owner is provably gone -----------------------
def held_stage(out: Path, name: str):
    """A staging folder whose lock is held (by this process, through its own descriptor)."""
    folder = out / name
    folder.mkdir(parents=True)
    fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return folder, fd


def test_a_live_writers_folder_is_kept_whatever_its_process_id(tmp_path):
    """A writer in another process-id namespace: its id means nothing here (a folder named
    after an id that does not exist here used to be removed while its writer ran); its
    held lock keeps the folder. A folder whose lock is free, or that has none, goes."""
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    live, fd = held_stage(tmp_path, f"{PARTIAL}{int(gone.stdout)}-abc")
    free, fd2 = held_stage(tmp_path, f"{PARTIAL}free")
    os.close(fd2)
    lockless = tmp_path / f"{PARTIAL}lockless"
    lockless.mkdir()
    try:
        with staged(tmp_path) as stage:
            (stage.path / "results.csv").write_text("whole")
        assert live.is_dir() and (live / LOCK).exists()
        assert not free.exists() and not lockless.exists()
    finally:
        os.close(fd)
    assert (tmp_path / "results.csv").read_text() == "whole"


CHILD = """
import sys, time
from forceimpedance.cli._common import staged
with staged(sys.argv[1]) as stage:
    (stage.path / "half.csv").write_text("half")
    print(stage.root, flush=True)
    time.sleep(float(sys.argv[2]))
"""


def test_a_writer_killed_outright_leaves_a_folder_the_next_one_removes(tmp_path):
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(tmp_path), "60"],
                             stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        root = Path(child.stdout.readline().strip())
        with staged(tmp_path) as stage:  # the child lives: its folder stays
            (stage.path / "a.csv").write_text("a")
        assert root.is_dir()
    finally:
        child.kill()
        child.wait()
        child.stdout.close()
    assert root.is_dir()  # SIGKILL: nothing cleaned up
    with staged(tmp_path) as stage:
        (stage.path / "b.csv").write_text("b")
    assert not root.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.csv"]


def _unshare_works() -> bool:
    try:
        return subprocess.run(["unshare", "--pid", "--fork", "true"],
                              capture_output=True, timeout=30).returncode == 0  # fmt: skip
    except (OSError, subprocess.TimeoutExpired):
        return False


@pytest.mark.skipif(not _unshare_works(), reason="needs unshare --pid")
def test_a_writer_in_another_pid_namespace_keeps_this_ones_folder(tmp_path):
    """A command in another process-id namespace (unshare --pid) writes into the same --out
    while this one stages: this one's folder and its files survive (this process's id
    does not exist there)."""
    with staged(tmp_path) as stage:
        (stage.path / "mine.csv").write_text("mine")
        subprocess.run(["unshare", "--pid", "--fork", sys.executable, "-c", CHILD,
                        str(tmp_path), "0"], check=True, capture_output=True)  # fmt: skip
        assert (stage.path / "mine.csv").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["half.csv", "mine.csv"]


# -- a sweep worker killed outright -------------------------------------------------------
def _workers() -> list[int]:
    """The process ids of this process's spawned multiprocessing children."""
    me, found = str(os.getpid()), []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmd = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if fields[1] == me and b"spawn_main" in cmd:
            found.append(int(stat.parent.name))
    return found


def _killer(stop: threading.Event, times: int | None) -> threading.Thread:
    """Kill (SIGKILL) spawned workers as they appear: ``times`` of them, or all until
    ``stop``."""
    def run():
        killed = 0
        while not stop.is_set() and (times is None or killed < times):
            for pid in _workers():
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
                    killed += 1
                    break
            time.sleep(0.3)

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th


@pytest.mark.slow  # 7 s; the default run has test_a_point_whose_worker_dies_alone_too_...
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux's /proc")
def test_a_sweep_goes_on_when_a_worker_is_killed(tmp_path, short_case2):
    """kill -9 of one worker: the points in flight run again (alone), the pool is rebuilt,
    every point has its row (the sweep used to end with BrokenProcessPool, exit 70, and no
    results.csv)."""
    spec = load_spec(sweep_spec(tmp_path, short_case2, "[20.0, 25.0, 30.0, 35.0, 40.0]"))
    out = tmp_path / "out"
    stop = threading.Event()
    killer = _killer(stop, times=1)
    try:
        counts = run_sweep(spec, out, workers=2, progress=False)
    finally:
        stop.set()
        killer.join()
    assert [r["status"] for r in counts["rows"]] == ["ok"] * 5
    assert counts["computed"] == 5
    assert len(list((out / "points").glob("*.json"))) == 5
    assert (out / "results.csv").is_file()


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux's /proc")
def test_a_point_whose_worker_dies_alone_too_is_an_error_row(tmp_path, short_case2):
    """Every worker killed as it appears: the points die in the pool and alone; each is a
    row with that error, not stored (a rerun computes it again); the sweep still ends."""
    spec = load_spec(sweep_spec(tmp_path, short_case2, "[20.0, 40.0]"))
    out = tmp_path / "out"
    stop = threading.Event()
    killer = _killer(stop, times=None)
    try:
        counts = run_sweep(spec, out, workers=2, progress=False)
    finally:
        stop.set()
        killer.join()
    for row in counts["rows"]:
        assert row["status"].startswith("error: its worker process died, in the pool and "
                                        "alone (killed by signal 9, SIGKILL)"), row  # fmt: skip
    assert counts["failed"] == 2
    assert not list((out / "points").glob("*.json")) and not list((out / "points").iterdir())
    assert (out / "results.csv").is_file()
