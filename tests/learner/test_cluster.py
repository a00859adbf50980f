"""Evaluation on a real Dask ``LocalCluster`` (stdlib/learner/cluster.py, issue 15): the same
results and counts as one process, faults survived, an unreachable scheduler reported."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed", reason="needs the cluster extra (btc[cluster])")
import dask  # noqa: E402
from btc.stdlib.learner import session  # noqa: E402
from btc.stdlib.learner.cluster import (  # noqa: E402
    CHUNK_JOBS,
    LOCAL_CONFIG,
    MAX_CHUNKS_PER_THREAD,
    Cluster,
    ClusterError,
    DaskBackend,
    EpisodeFailed,
    chunks_per_thread,
    decode,
    encode,
)
from btc.stdlib.learner.fitness import Evaluator, Outcome, Trace  # noqa: E402
from btc.stdlib.learner.learner import Learner, Settings  # noqa: E402
from toy import ACTIONS, CONDITIONS, BrokenToyTask, SlowToyTask, ToyTask  # noqa: E402

from btc.ast import Fallback, Leaf, Sequence  # noqa: E402
from btc.cli import main  # noqa: E402

MAPS = ["...#.....E....#..E....#.", "..E...#...#..E...E...", "....#...E..."]
TREES = [
    None,
    *ACTIONS,
    Sequence([Leaf("right"), Leaf("jump")]),
    Sequence([Leaf("shoot"), Leaf("right")]),
    Fallback([Sequence([Leaf("wall", (1,)), Leaf("jump"), Leaf("right")]), Leaf("right")]),
    Fallback([Sequence([Leaf("enemy", (1,)), Leaf("shoot")]), Leaf("right")]),
]

TOY_DIR = str(Path(__file__).resolve().parent)


@pytest.fixture(scope="module", autouse=True)
def _workers_import_the_toy_task():
    """Worker processes unpickle the toy tasks by module name: put tests/learner on their path."""
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (TOY_DIR, old) if p)
    yield
    if old is None:
        os.environ.pop("PYTHONPATH")
    else:
        os.environ["PYTHONPATH"] = old


def local_cluster(n_workers: int):
    return distributed.LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=50,
    )


@pytest.fixture(scope="module")
def shared(_workers_import_the_toy_task):
    """One LocalCluster of 2 worker processes for the tests that do not hurt it."""
    with local_cluster(2) as local:
        with Cluster(local.scheduler_address) as cluster:
            yield cluster


def evaluate(evaluator: Evaluator):
    """Every kind of batch: plain, traced, recorded; what they returned and the counters."""
    plain = evaluator.outcomes(TREES)
    evaluator.set_active([0, 2])
    traced = evaluator.outcomes(TREES[4:], trace=True)
    evaluator.set_active([0, 1, 2])
    usages = [evaluator.usage(t) for t in TREES[1:]]
    traces = {k: evaluator.traces[k] for k in sorted(evaluator.traces, key=repr)}
    counts = (evaluator.episodes, evaluator.cache_hits, evaluator.ticks)
    return plain, traced, usages, traces, counts


def reference(task_type=ToyTask):
    with Evaluator(task_type(MAPS)) as evaluator:
        return evaluate(evaluator)


def test_results_and_counts_are_those_of_one_process(shared):
    backend = shared.backend(ToyTask(MAPS))
    with Evaluator(ToyTask(MAPS), backend=backend) as evaluator:
        got = evaluate(evaluator)
    assert got == reference()
    assert backend.batches >= 3 and backend.chunks > backend.batches  # batches were cut up
    assert backend.resubmitted == 0


def test_the_learner_finds_the_same_tree_with_the_same_counts(shared):
    def run(backend):
        with Evaluator(ToyTask(MAPS[:2]), backend=backend) as evaluator:
            result = Learner(evaluator, Settings(seed=3, tau=3)).run()
            return result.tree, result.fitness, evaluator.episodes, evaluator.cache_hits

    assert run(shared.backend(ToyTask(MAPS[:2]))) == run(None)


def test_a_small_batch_is_one_call_per_worker(shared):
    """A batch too small to cut further goes as one chunk to each worker, not both chunks to
    the first worker that starts."""
    backend = shared.backend(ToyTask(MAPS))
    jobs = [(t, lv, None) for t in TREES for lv in range(len(MAPS))]
    task = ToyTask(MAPS)
    assert backend.map("run", jobs) == [task.run(t, lv) for t, lv, _ in jobs]
    assert sorted(backend.played.values()) == [1, 1]
    assert sorted(backend.played) == sorted(shared.client.nthreads())


def test_batches_are_cut_by_size():
    assert chunks_per_thread(30, 2) == chunks_per_thread(240, 2) == chunks_per_thread(0, 2) == 1
    assert chunks_per_thread(2 * CHUNK_JOBS * 2, 2) == 2
    assert chunks_per_thread(3000, 2) == chunks_per_thread(10**6, 100) == MAX_CHUNKS_PER_THREAD
    assert chunks_per_thread(3000, 100) == 1


def test_an_episode_that_raises_is_reported_not_retried(shared):
    backend = shared.backend(BrokenToyTask(MAPS))
    with pytest.raises(EpisodeFailed, match="level [01] is broken"):
        backend.map("run", [(Leaf("right"), 0, None), (Leaf("left"), 1, None)])
    assert backend.resubmitted == 0


def test_a_worker_killed_mid_batch_loses_and_doubles_nothing(_workers_import_the_toy_task):
    killed: list[int] = []
    with local_cluster(2) as local, Cluster(local.scheduler_address) as cluster:

        def kill_one(attempt: int, futures) -> None:
            if killed:
                return
            time.sleep(0.3)  # the chunks (0.1 s an episode) are running now
            pids = cluster.client.run(os.getpid)
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

        backend = cluster.backend(SlowToyTask(MAPS, delay=0.1), on_submit=kill_one)
        with Evaluator(SlowToyTask(MAPS, delay=0.1), backend=backend) as evaluator:
            plain = evaluator.outcomes(TREES)
            counts = (evaluator.episodes, evaluator.cache_hits, evaluator.ticks)
        assert killed and killed[0] not in cluster.client.run(os.getpid).values()
        assert backend.resubmitted > 0  # the victim's chunks were played by the other worker
    with Evaluator(ToyTask(MAPS)) as one:
        assert plain == one.outcomes(TREES)
        assert counts == (one.episodes, one.cache_hits, one.ticks)


def test_workers_that_join_late_take_the_batch(_workers_import_the_toy_task):
    """A batch sent to a scheduler with no worker waits for one; a second worker that joins
    after the task was scattered changes nothing."""
    with local_cluster(0) as local, Cluster(local.scheduler_address) as cluster:
        assert cluster.client.nthreads() == {}
        threading.Timer(1.0, local.scale, (1,)).start()
        backend = cluster.backend(ToyTask(MAPS))
        with Evaluator(ToyTask(MAPS), backend=backend) as evaluator:
            first = evaluate(evaluator)
        local.scale(2)
        cluster.client.wait_for_workers(2, timeout=60)
        cluster.forget_workers()  # else the next batch may not ask the scheduler for a second
        backend.tasks_per_worker = 8  # more chunks than the first worker holds threads for
        with Evaluator(ToyTask(MAPS), backend=backend) as evaluator:
            second = evaluate(evaluator)
            assert backend.players == sorted(cluster.client.nthreads())  # the late one plays
    assert first == second == reference()


def test_local_workers_ignore_ctrl_c_and_run_quieter():
    """Ctrl-C reaches the whole process group; the client handles it (writes the best tree).
    The workers run with LOCAL_CONFIG (handed over by their nannies)."""
    with Cluster("local:1") as cluster:
        settings = cluster.client.run(lambda: {k: dask.config.get(k) for k in LOCAL_CONFIG})
        assert list(settings.values()) == [LOCAL_CONFIG]
        (pid,) = cluster.client.run(os.getpid).values()
        os.kill(pid, signal.SIGINT)
        time.sleep(1.0)
        assert list(cluster.client.run(os.getpid).values()) == [pid]
        backend = cluster.backend(ToyTask(MAPS))
        jobs = [(Leaf("right"), 0, None), (Leaf("jump"), 1, None)]
        assert backend.map("run", jobs) == [ToyTask(MAPS).run(n, lv) for n, lv, _ in jobs]


def test_a_scheduler_without_workers_is_a_clear_error_after_the_wait():
    with local_cluster(0) as local, Cluster(local.scheduler_address, worker_timeout=1) as cluster:
        backend = cluster.backend(ToyTask(MAPS))
        with pytest.raises(ClusterError, match="no Dask worker joined"):
            backend.map("run", [(Leaf("right"), 0, None), (Leaf("left"), 1, None)])


def test_a_lost_batch_is_submitted_again(shared, monkeypatch):
    """A failure Dask does not recover from by itself (here: the players cancelled mid-batch,
    their actors gone, as when the scheduler goes away) makes new players take the unfinished
    chunks."""
    backend = shared.backend(SlowToyTask(MAPS, delay=0.05))

    def cancel_all(attempt: int, futures) -> None:
        if attempt == 0:
            time.sleep(0.1)
            shared.client.cancel(futures, force=True)

    backend.on_submit = cancel_all
    # More chunks than are in flight at once: the calls sent after the cancel find no player
    # (those already on a worker are played by the actor they found there).
    backend.tasks_per_worker = 4
    jobs = [(t, lv, None) for t in TREES for lv in range(len(MAPS))]
    results = backend.map("run", jobs)
    assert backend.resubmitted > 0
    task = ToyTask(MAPS)
    assert results == [task.run(t, lv) for t, lv, _ in jobs]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_scheduler_restart_mid_batch_is_survived(_workers_import_the_toy_task, tmp_path):
    """The scheduler (a `dask scheduler` process) is killed while a batch runs and a new one
    starts on the same port with a new worker: the client reconnects, the task is scattered
    again and the unfinished chunks go again."""
    address = f"tcp://127.0.0.1:{free_port()}"
    port = address.rpartition(":")[2]
    # Not in the checkout: its btc/ directory would shadow the installed package.
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    procs: list[subprocess.Popen] = []

    def scheduler() -> None:
        cli = [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1"]
        procs.append(subprocess.Popen([*cli, "--port", port, "--dashboard-address", ":0"], **quiet))

    def worker() -> None:
        cli = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1"]
        procs.append(subprocess.Popen([*cli, "--no-nanny", "--dashboard-address", ":0"], **quiet))

    def restart(attempt: int, futures) -> None:
        if attempt == 0:
            time.sleep(0.3)
            procs[0].kill()
            procs[0].wait()
            scheduler()
            worker()

    try:
        scheduler()
        worker()
        with Cluster(address, timeout=30) as cluster:
            backend = cluster.backend(SlowToyTask(MAPS, delay=0.05), on_submit=restart)
            # Two chunks for the one worker: the one waiting there when its scheduler goes
            # is lost with it (a lone chunk may be played to the end and come back).
            backend.tasks_per_worker = 2
            jobs = [(t, lv, None) for t in TREES for lv in range(len(MAPS))]
            results = backend.map("run", jobs)
            assert backend.resubmitted > 0
    finally:
        for proc in procs:
            proc.kill()
            proc.wait()
    task = ToyTask(MAPS)
    assert results == [task.run(t, lv) for t, lv, _ in jobs]


def test_a_batch_whose_last_worker_died_is_a_clear_error_not_a_hang(tmp_path):
    """The only worker (no nanny to restart it) is killed mid-batch and none joins."""
    address = f"tcp://127.0.0.1:{free_port()}"
    port = address.rpartition(":")[2]
    # Not in the checkout: its btc/ directory would shadow the installed package.
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    scheduler = ["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", port]
    worker = ["distributed.cli.dask_worker", address, "--nthreads", "1", "--no-nanny"]
    procs = [
        subprocess.Popen([sys.executable, "-m", *scheduler, "--dashboard-address", ":0"], **quiet),
        subprocess.Popen([sys.executable, "-m", *worker, "--dashboard-address", ":0"], **quiet),
    ]

    def kill_worker(attempt: int, futures) -> None:
        time.sleep(0.3)
        procs[1].kill()

    try:
        with Cluster(address, timeout=30, worker_timeout=2) as cluster:
            cluster.workers()  # wait for the worker
            backend = cluster.backend(SlowToyTask(MAPS, delay=0.1), on_submit=kill_worker)
            jobs = [(t, lv, None) for t in TREES for lv in range(len(MAPS))]
            with pytest.raises(ClusterError, match="no Dask worker"):
                backend.map("run", jobs)
    finally:
        for proc in procs:
            proc.kill()
            proc.wait()


def test_an_unreachable_scheduler_is_a_clear_error_within_the_timeout():
    address = f"tcp://127.0.0.1:{free_port()}"
    start = time.monotonic()
    with pytest.raises(ClusterError, match=f"cannot reach the Dask scheduler at {address}"):
        Cluster(address, timeout=1)
    assert time.monotonic() - start < 15  # a generous bound: the point is "not hanging"


@pytest.mark.parametrize("address", ["local:0", "local:x", "nowhere"])
def test_a_bad_address_is_a_clear_error(address):
    with pytest.raises(ClusterError, match="bad --cluster"):
        Cluster(address)


# -- plain records ------------------------------------------------------------------------------


def test_records_round_trip_exactly():
    outcome = Outcome(0.25, False, 17, "dead", 3.5, 9)
    assert decode("run", encode("run", outcome)) == outcome
    usage = {(): 3, (0,): 1, (1, 2): 2}
    assert decode("record", encode("record", (outcome, usage))) == (outcome, usage)
    trace = Trace(
        (0.0, 1.5, 2),
        (0, 5, 7),
        tuple(CONDITIONS),
        True,
        outcome,
        (frozenset({"right", "jump"}), frozenset(), 3, ("a", 1)),
        "fell",
    )
    assert decode("trace", encode("trace", trace)) == trace


@pytest.mark.parametrize(
    ("kind", "record"),
    [
        ("run", [0.5, False, 3, "win", 1.0]),  # a field missing
        ("run", [0.5, 1, 3, "win", 1.0, -1]),  # won is not a bool
        ("run", [0.5, False, True, "win", 1.0, -1]),  # ticks is not a number
        ("run", {"__reduce__": "os.system"}),
        ("record", [[0.5, False, 3, "win", 1.0, -1], [[["0"], 1]]]),  # an address of strings
        ("trace", {"xs": []}),
    ],
)
def test_a_malformed_record_is_refused(kind, record):
    with pytest.raises(ClusterError, match="malformed"):
        decode(kind, record)


def test_a_reply_that_is_not_json_text_is_refused():
    with pytest.raises(ClusterError, match="not a JSON text"):
        DaskBackend._records("run", Outcome(1.0, True, 1), 1)
    with pytest.raises(ClusterError, match="2 results for 1"):
        DaskBackend._records(
            "run", '{"ok": [[1.0, true, 1, "", 0.0, -1], [1.0, true, 1, "", 0.0, -1]]}', 1
        )


# -- btc learn --cluster ------------------------------------------------------------------------

SMALL_TESTBED_1 = """\
name: small-testbed-1
generate: {seed: 1, length: 60, difficulty: 1, enemies: none, gaps: false}
mario: {mode: fire}
time_limit: 1500
"""


@pytest.fixture
def level(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_TESTBED_1)
    return str(path)


def learn(*args: str) -> int:
    return main(["learn", "-q", *args])


def test_learn_on_a_local_cluster_is_byte_identical_to_one_worker(level, tmp_path):
    out = tmp_path / "t.bt"
    assert learn(level, "-o", str(out), "--seed", "4", "--workers", "1", "--no-timing") == 0
    one = out.read_bytes()
    assert learn(level, "-o", str(out), "--seed", "4", "--cluster", "local:2", "--no-timing") == 0
    assert out.read_bytes() == one


def test_learn_resumes_on_a_cluster_a_run_checkpointed_on_one_process(
    shared, level, tmp_path, monkeypatch
):
    out, ckpt, log = tmp_path / "t.bt", tmp_path / "run.ckpt", tmp_path / "run.jsonl"
    common = ["-o", str(out), "--no-timing", "--seed", "2"]
    assert learn(level, *common, "--workers", "1", "--log", str(log)) == 0
    uninterrupted = out.read_bytes()
    batches = len(log.read_text().splitlines())
    left = [batches // 2]

    def interrupt(progress, event):
        left[0] -= 1
        if left[0] < 0:
            raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(session.Progress, "__call__", interrupt)
        assert learn(level, *common, "--workers", "1", "--checkpoint", str(ckpt)) == 130
    assert learn("--resume", str(ckpt), *common, "--cluster", shared.address) == 0
    assert out.read_bytes() == uninterrupted


def test_learn_reports_an_unreachable_scheduler_with_exit_2(level, tmp_path, capsys):
    address = f"tcp://127.0.0.1:{free_port()}"
    out = tmp_path / "t.bt"
    code = learn(level, "-o", str(out), "--cluster", address, "--cluster-timeout", "1")
    assert code == 2
    err = capsys.readouterr().err
    assert f"cannot reach the Dask scheduler at {address}" in err
    assert "Traceback" not in err
    assert not out.exists()


def test_learn_refuses_workers_with_a_cluster(level, tmp_path, capsys):
    code = learn(level, "-o", str(tmp_path / "t.bt"), "--workers", "2", "--cluster", "local:2")
    assert code == 2
    assert "exclude each other" in capsys.readouterr().err


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs openssl to make certificates")
def test_tls_as_docs_learning_md_sets_it_up(tmp_path):
    """A TLS scheduler and worker with certificates of a private CA; the client's settings
    from the Dask configuration, as docs/learning.md describes; without them a clear error."""

    def run(command: str) -> None:
        subprocess.run(["openssl", *command.split()], cwd=tmp_path, check=True, capture_output=True)

    (tmp_path / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    new_key = "-newkey rsa:2048 -nodes -keyout"
    run(f"req -x509 {new_key} ca.key -out ca.pem -days 1 -subj /CN=btc-test-ca")
    for name in ("node", "client"):
        run(f"req {new_key} {name}.key -out {name}.csr -subj /CN=localhost")
        run(
            f"x509 -req -in {name}.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out {name}.pem "
            "-days 1 -extfile ext.cnf"
        )
    files = {n: str(tmp_path / n) for n in ("ca.pem", "node.pem", "node.key", "client.pem")}
    tls = ["--tls-ca-file", files["ca.pem"], "--tls-cert", files["node.pem"]]
    tls += ["--tls-key", files["node.key"], "--dashboard-address", ":0"]
    port = str(free_port())
    address = f"tls://127.0.0.1:{port}"
    # Not in the checkout: its btc/ directory would shadow the installed package.
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    scheduler = ["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", port]
    worker = ["distributed.cli.dask_worker", address, "--nthreads", "1", "--no-nanny"]
    procs = [
        subprocess.Popen([sys.executable, "-m", *scheduler, "--protocol", "tls", *tls], **quiet),
        subprocess.Popen([sys.executable, "-m", *worker, *tls], **quiet),
    ]
    try:
        with pytest.raises(ClusterError, match="needs the TLS settings"):
            Cluster(address, timeout=10)
        import dask

        settings = {
            "distributed.comm.require-encryption": True,
            "distributed.comm.tls.ca-file": files["ca.pem"],
            "distributed.comm.tls.client.cert": files["client.pem"],
            "distributed.comm.tls.client.key": str(tmp_path / "client.key"),
        }
        with dask.config.set(settings), Cluster(address, timeout=20) as cluster:
            backend = cluster.backend(ToyTask(MAPS))
            jobs = [(t, lv, None) for t in TREES for lv in range(len(MAPS))]
            results = backend.map("run", jobs)
    finally:
        for proc in procs:
            proc.kill()
            proc.wait()
    task = ToyTask(MAPS)
    assert results == [task.run(t, lv) for t, lv, _ in jobs]
