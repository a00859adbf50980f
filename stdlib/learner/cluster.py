"""Evaluation on a Dask distributed cluster: ``btc learn --cluster tcp://HOST:8786``.

The :class:`~.fitness.Evaluator` hands each batch of cache misses to a *backend*
(:class:`Backend`): a ``map(kind, jobs)`` that plays the jobs and returns their results in
submission order.  Without one it uses its own process pool; :class:`DaskBackend` sends the
batch to the workers of a ``distributed.Client`` instead:

* the task (the level set) is **scattered once** to every worker (``broadcast=True``; a worker
  that joins later fetches it from a peer) and every chunk of a batch names it, so a batch ships
  only the candidate trees;
* a batch is cut into about ``tasks_per_worker`` chunks per worker thread (one Dask task each:
  a task costs the scheduler a round trip, an episode a millisecond);
* results come back as **plain records** (a JSON text of numbers, strings, lists) and are
  rebuilt into :class:`~.fitness.Outcome` / :class:`~.fitness.Trace` here, with every type
  checked; a worker's exception comes back as a message, not as a pickled object;
* **faults**: Dask reruns the chunk of a worker that dies; when that is not enough (the chunk
  killed ``allowed-failures`` workers, the scheduler restarted, the task data was lost) the
  chunks not yet finished are submitted again, up to ``retries`` times.  A batch's results are
  stored by the Evaluator only once the whole batch is back, so nothing is lost or counted
  twice and the episode counts are those of a run on one process.

The cluster must be trusted all the same: Dask itself sends the task graph and its own error
messages as pickles (docs/learning.md, "Learning on a Dask cluster").
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import pickle
import signal
import threading
import time
import traceback
import uuid
from collections.abc import Callable, Iterator
from typing import Any, Protocol

from btc.ast import Leaf, Node
from btc.errors import BTError

from .fitness import Outcome, Task, Trace

__all__ = [
    "Backend",
    "Cluster",
    "ClusterError",
    "DaskBackend",
    "EpisodeFailed",
    "CONNECT_TIMEOUT",
    "RETRIES",
    "decode",
    "encode",
]

#: Seconds to wait for the scheduler before giving up (and for a lost one to come back).
CONNECT_TIMEOUT = 5.0
#: Times a batch is submitted again after a failure Dask did not recover from by itself.
RETRIES = 3
#: Seconds a batch waits for a first worker to join a scheduler that has none.
WORKER_TIMEOUT = 60.0

Job = tuple[Node | None, int, Any]


class Backend(Protocol):
    """Where an Evaluator's batches are played (``kind``: "run", "trace" or "record")."""

    def map(self, kind: str, jobs: list[Job]) -> list[Any]: ...

    def close(self) -> None: ...


class ClusterError(BTError):
    """The cluster cannot be used: unreachable scheduler, no worker, a bad record."""


class EpisodeFailed(RuntimeError):
    """An episode raised on a worker (a bug, not a fault of the cluster: not retried)."""


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise ClusterError(
            "--cluster needs Dask distributed: pip install 'btc[cluster]'", key="--cluster"
        ) from None
    return distributed


# -- plain records ------------------------------------------------------------------------------


def _outcome_record(o: Outcome) -> list[Any]:
    return [o.fitness, o.won, o.ticks, o.status, o.distance, o.simulated]


def _effect_record(value: Any) -> Any:
    """An effect (a hashable the task compares) as JSON: ints and strings as they are,
    frozensets and tuples tagged so that they come back as what they were."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, frozenset):
        return {"set": sorted((_effect_record(v) for v in value), key=repr)}
    if isinstance(value, tuple):
        return {"tuple": [_effect_record(v) for v in value]}
    raise TypeError(f"an effect of type {type(value).__name__} cannot travel as a plain record")


def encode(kind: str, result: Any) -> Any:
    """A worker's result as a JSON-able record (the inverse of :func:`decode`)."""
    if kind == "run":
        return _outcome_record(result)
    if kind == "record":
        outcome, usage = result
        return [_outcome_record(outcome), [[list(a), bits] for a, bits in usage.items()]]
    trace: Trace = result
    return {
        "xs": list(trace.xs),
        "masks": list(trace.masks),
        "conditions": [[c.name, list(c.args)] for c in trace.conditions],
        "died": trace.died,
        "outcome": _outcome_record(trace.outcome),
        "effects": [_effect_record(e) for e in trace.effects],
        "cause": trace.cause,
    }


class _Malformed(Exception):
    pass


def _check(value: Any, *types: type) -> Any:
    # bool is an int in Python: a field that wants a number must not take true/false silently.
    if isinstance(value, bool) and bool not in types:
        raise _Malformed(f"{value!r} where a number was expected")
    if not isinstance(value, types):
        raise _Malformed(f"{type(value).__name__} where {types[0].__name__} was expected")
    return value


def _list(value: Any) -> list[Any]:
    return _check(value, list)


def _outcome(record: Any) -> Outcome:
    fields = _list(record)
    if len(fields) != 6:
        raise _Malformed("an outcome has 6 fields")
    fitness, won, ticks, status, distance, simulated = fields
    return Outcome(
        fitness=float(_check(fitness, float, int)),
        won=_check(won, bool),
        ticks=_check(ticks, int),
        status=_check(status, str),
        distance=float(_check(distance, float, int)),
        simulated=_check(simulated, int),
    )


def _effect(record: Any) -> Any:
    if record is None or isinstance(record, bool | int | float | str):
        return record
    if isinstance(record, dict) and len(record) == 1:
        ((tag, items),) = record.items()
        if tag == "set":
            return frozenset(_effect(v) for v in _list(items))
        if tag == "tuple":
            return tuple(_effect(v) for v in _list(items))
    raise _Malformed("an effect is a number, a string, or a tagged set or tuple")


def _condition(record: Any) -> Leaf:
    fields = _list(record)
    if len(fields) != 2:
        raise _Malformed("a condition is [name, args]")
    name, args = fields
    return Leaf(_check(name, str), [_check(a, bool, int, float, str) for a in _list(args)])


def decode(kind: str, record: Any) -> Any:
    """Rebuild a result from its plain record, checking every type (:class:`ClusterError` on
    anything else: a worker's data is never trusted to be what it claims)."""
    try:
        if kind == "run":
            return _outcome(record)
        if kind == "record":
            outcome, usage = _list(record)
            rebuilt: dict[tuple[int, ...], int] = {}
            for entry in _list(usage):
                address, bits = _list(entry)
                rebuilt[tuple(_check(i, int) for i in _list(address))] = _check(bits, int)
            return _outcome(outcome), rebuilt
        if kind == "trace":
            fields = _check(record, dict)
            expected = {"xs", "masks", "conditions", "died", "outcome", "effects", "cause"}
            if set(fields) != expected:
                raise _Malformed(f"a trace has the fields {sorted(expected)}")
            return Trace(
                xs=tuple(_check(x, float, int) for x in _list(fields["xs"])),
                masks=tuple(_check(m, int) for m in _list(fields["masks"])),
                conditions=tuple(_condition(c) for c in _list(fields["conditions"])),
                died=_check(fields["died"], bool),
                outcome=_outcome(fields["outcome"]),
                effects=tuple(_effect(e) for e in _list(fields["effects"])),
                cause=_check(fields["cause"], str),
            )
        raise _Malformed(f"unknown kind {kind!r}")
    except (_Malformed, TypeError, ValueError) as e:
        raise ClusterError(f"a Dask worker sent a malformed {kind} result: {e}") from None


# -- worker side --------------------------------------------------------------------------------

_LOCAL = threading.local()


def _own_task(task: Task, token: str) -> Task:
    """This thread's copy of the scattered task: a worker with several threads hands the same
    object to all of them, and a task's caches (compiled trees, checkpoints) are not
    thread-safe."""
    copies = getattr(_LOCAL, "tasks", None)
    if copies is None:
        copies = _LOCAL.tasks = {}
    own = copies.get(token)
    if own is None:
        if len(copies) >= 4:  # a run uses one or two tasks (training, validation)
            copies.clear()
        own = copies[token] = pickle.loads(pickle.dumps(task))
    return own


def play_chunk(task: Task, token: str, kind: str, jobs: list[Job]) -> str:
    """Play ``jobs`` on a worker; a JSON text: ``{"ok": [record, ...]}`` or ``{"error": ...}``.

    Exceptions are caught here so that only text travels back to the client."""
    try:
        own = _own_task(task, token)
        records = []
        for node, level, hint in jobs:
            if kind == "record":
                result = own.record(node, level)
            elif kind == "trace":
                result = own.trace(node, level) if hint is None else own.trace(node, level, hint)
            else:
                result = own.run(node, level) if hint is None else own.run(node, level, hint)
            records.append(encode(kind, result))
        return json.dumps({"ok": records})
    except Exception as e:  # noqa: BLE001 (reported to the client as text)
        return json.dumps(
            {"error": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc()}
        )


def shippable(task: Task) -> Task:
    """``task`` as it is sent to remote workers: its own ``shippable()`` copy when it has one
    (the platformer's travels with its parsed levels), else the task itself."""
    ship = getattr(task, "shippable", None)
    return ship() if callable(ship) else task


# -- client side --------------------------------------------------------------------------------


@contextlib.contextmanager
def _no_sigint() -> Iterator[None]:
    """Ignore SIGINT while processes are started (a disposition that survives exec)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class Cluster:
    """A client of a Dask scheduler: ``tcp://HOST:PORT``, ``tls://HOST:PORT`` (TLS settings
    from the Dask configuration, ``distributed.comm.tls``), or ``local:N`` for a
    ``LocalCluster`` of N single-threaded worker processes started here."""

    def __init__(
        self,
        address: str,
        *,
        timeout: float = CONNECT_TIMEOUT,
        retries: int = RETRIES,
        worker_timeout: float = WORKER_TIMEOUT,
    ) -> None:
        distributed = _distributed()
        self.address = address
        self.timeout = timeout
        self.retries = retries
        self.worker_timeout = worker_timeout
        self.local: Any = None
        self._threads = 0  # worker threads, as last asked (see workers())
        self._asked = 0.0
        if address.startswith("local:"):
            count = address.partition(":")[2]
            if not count.isdigit() or int(count) < 1:
                raise ClusterError(
                    f"bad --cluster {address!r}: local:N wants a number of workers N ≥ 1",
                    key="--cluster",
                )
            import dask

            # The workers' statistical profiler samples every 10 ms: CPU the episodes need.
            # Ctrl-C is the client's business (it writes the best tree, as with the pool):
            # worker processes started while SIGINT is ignored keep ignoring it.
            with dask.config.set({"distributed.worker.profile.enabled": False}), _no_sigint():
                self.local = distributed.LocalCluster(
                    n_workers=int(count),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",  # any free port: 8787 may be another cluster's
                    silence_logs=logging.ERROR,
                )
            # Its shutdown is logged at INFO after silence_logs is undone: not the user's news.
            logging.getLogger("distributed").setLevel(logging.ERROR)
            self._target: Any = self.local.scheduler_address
        elif "://" in address or ":" in address:
            self._target = address
        else:
            raise ClusterError(
                f"bad --cluster {address!r}: want tcp://HOST:PORT, tls://HOST:PORT or local:N",
                key="--cluster",
            )
        self.client = self._connect()

    def _connect(self) -> Any:
        distributed = _distributed()
        if isinstance(self._target, str) and self._target.startswith("tls://"):
            import dask

            if not dask.config.get("distributed.comm.tls.ca-file", None):
                # Refused before a Client exists: a Client that fails in its constructor
                # leaves its event-loop thread behind, and the next Client of the process
                # could then fail to start its own (seen under load).
                raise ClusterError(
                    f"cannot connect to the Dask scheduler at {self.address}: no TLS CA file "
                    "(tls:// needs the TLS settings of the Dask configuration, docs/learning.md)"
                )
        try:
            # Results are JSON text: the client needs no deserializer but msgpack for them.
            return distributed.Client(
                self._target,
                timeout=self.timeout,
                set_as_default=False,
                deserializers=["msgpack"],
            )
        except (OSError, TimeoutError) as e:
            raise ClusterError(
                f"cannot reach the Dask scheduler at {self.address} within {self.timeout:g} s"
                f" ({type(e).__name__}: {e})"
            ) from None
        except (TypeError, ValueError) as e:  # Dask's word for tls:// without TLS settings
            raise ClusterError(
                f"cannot connect to the Dask scheduler at {self.address}: {e} (tls:// needs "
                "the TLS settings of the Dask configuration, docs/learning.md)"
            ) from None

    def reconnect(self) -> None:
        """Wait for a lost scheduler to come back (the client's own reconnection, else a new
        client), for up to ``timeout`` seconds."""
        deadline = time.monotonic() + self.timeout
        while self.client.status in ("connecting", "newly-created"):
            if time.monotonic() > deadline:
                break
            time.sleep(0.1)
        self._threads = 0  # ask again
        if self.client.status == "running":
            return
        try:
            self.client.close(timeout=1)
        except Exception:  # noqa: BLE001 (the old client is gone either way)
            pass
        while True:
            try:
                self.client = self._connect()
                return
            except ClusterError:
                if time.monotonic() > deadline:
                    raise

    def workers(self) -> int:
        """Worker threads connected (waiting for a first one if there are none); asked of the
        scheduler at most once a second, a round trip that costs a few ms of every batch."""
        now = time.monotonic()
        if self._threads and now - self._asked < 1.0:
            return self._threads
        threads = sum(self.client.nthreads().values())
        if threads == 0:
            try:
                self.client.wait_for_workers(1, timeout=self.worker_timeout)
            except (TimeoutError, OSError):
                raise self._no_worker() from None
            threads = sum(self.client.nthreads().values())
        self._threads, self._asked = max(1, threads), time.monotonic()
        return self._threads

    def _no_worker(self) -> ClusterError:
        return ClusterError(
            f"no Dask worker joined the scheduler at {self.address} within "
            f"{self.worker_timeout:g} s (start one with `dask worker {self.address}`)"
        )

    def wait(self, futures: list[Any]) -> None:
        """Wait until every future is finished, failed or cancelled (Dask reruns a dead
        worker's chunks meanwhile), or raise once no worker has been there for
        ``worker_timeout`` seconds (rather than wait for ever)."""
        distributed = _distributed()
        alone_since: float | None = None
        pending = list(futures)
        while pending:
            try:
                for _ in distributed.as_completed(pending, loop=self.client.loop, timeout=1.0):
                    pass
                return
            except TimeoutError:
                pending = [f for f in futures if f.status == "pending"]
                if self.client.nthreads():
                    alone_since = None
                elif alone_since is None:
                    alone_since = time.monotonic()
                elif time.monotonic() - alone_since > self.worker_timeout:
                    raise self._no_worker() from None

    def backend(self, task: Task, **options: Any) -> DaskBackend:
        return DaskBackend(self, task, **options)

    def close(self) -> None:
        try:
            self.client.close()
        finally:
            if self.local is not None:
                self.local.close()
                self.local = None

    def __enter__(self) -> Cluster:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class DaskBackend:
    """Plays an Evaluator's batches on a :class:`Cluster` (see the module docstring).

    Counters: ``batches`` sent, ``chunks`` (Dask tasks) completed, ``resubmitted`` chunks."""

    def __init__(
        self,
        cluster: Cluster,
        task: Task,
        *,
        tasks_per_worker: int = 2,
        on_submit: Callable[[int, list[Any]], None] | None = None,
    ) -> None:
        self.cluster = cluster
        self.task = shippable(task)
        self.tasks_per_worker = max(1, int(tasks_per_worker))
        self.token = uuid.uuid4().hex
        self.batches = 0
        self.chunks = 0
        self.resubmitted = 0
        #: Called with the attempt number and the chunks' futures once a batch is submitted
        #: (tests use it to hurt the cluster mid-batch).
        self.on_submit = on_submit
        self._data: Any = None

    def _scattered(self) -> Any:
        if self._data is None:
            self._data = self.cluster.client.scatter(self.task, broadcast=True, hash=False)
        return self._data

    def map(self, kind: str, jobs: list[Job]) -> list[Any]:
        """The results of ``jobs`` in submission order."""
        self.batches += 1
        done: dict[int, list[Any]] = {}
        chunks: list[list[Job]] = []
        last = ""
        for attempt in range(self.cluster.retries + 1):
            futures: list[Any] = []
            try:
                threads = self.cluster.workers()
                if not chunks:
                    size = max(1, math.ceil(len(jobs) / (self.tasks_per_worker * threads)))
                    chunks = [jobs[i : i + size] for i in range(0, len(jobs), size)]
                data = self._scattered()
                client = self.cluster.client
                todo = [i for i in range(len(chunks)) if i not in done]
                # One graph update for the whole batch, one gather for its results: a round
                # trip per chunk would cost more than its episodes (bench/cluster_scaling.py).
                futures = client.map(
                    play_chunk,
                    [data] * len(todo),
                    [self.token] * len(todo),
                    [kind] * len(todo),
                    [chunks[i] for i in todo],
                    key=[f"btc-{kind}-{self.token}-{self.batches}-{i}-{attempt}" for i in todo],
                    pure=False,
                )
                if self.on_submit is not None:
                    self.on_submit(attempt, list(futures))
                self.cluster.wait(futures)
                finished = [
                    (i, f) for i, f in zip(todo, futures, strict=True) if f.status == "finished"
                ]
                texts = client.gather([f for _, f in finished]) if finished else []
                for (i, _), text in zip(finished, texts, strict=True):
                    done[i] = self._records(kind, text, len(chunks[i]))
                    self.chunks += 1
                for future in futures:
                    if future.status != "finished":
                        future.result()  # raises what became of it
                        raise RuntimeError(f"a chunk ended {future.status}")
                break
            except (ClusterError, EpisodeFailed):
                raise
            except Exception as e:  # noqa: BLE001 (Dask's failures: lost worker, scheduler, data)
                last = f"{type(e).__name__}: {e}"
                for future in futures:
                    future.release()
                self.resubmitted += len(chunks) - len(done)
                self._data = None  # the scattered copy may be gone too: send it again
                self.cluster.reconnect()
        else:
            raise ClusterError(
                f"a batch failed {self.cluster.retries + 1} times on the Dask cluster at "
                f"{self.cluster.address} ({last})"
            )
        return [result for i in range(len(chunks)) for result in done[i]]

    @staticmethod
    def _records(kind: str, text: Any, expected: int) -> list[Any]:
        if not isinstance(text, str):
            raise ClusterError(f"a Dask worker sent a {type(text).__name__}, not a JSON text")
        try:
            reply = json.loads(text)
        except ValueError as e:
            raise ClusterError(f"a Dask worker sent bad JSON: {e}") from None
        if isinstance(reply, dict) and "error" in reply:
            raise EpisodeFailed(
                f"an episode failed on a Dask worker: {reply['error']}\n"
                f"{reply.get('traceback', '')}"
            )
        if not isinstance(reply, dict) or not isinstance(reply.get("ok"), list):
            raise ClusterError("a Dask worker sent a reply without results")
        if len(reply["ok"]) != expected:
            raise ClusterError(
                f"a Dask worker sent {len(reply['ok'])} results for {expected} episodes"
            )
        return [decode(kind, record) for record in reply["ok"]]

    def close(self) -> None:
        if self._data is not None:
            try:
                self._data.release()
            except Exception:  # noqa: BLE001 (the client may be closed already)
                pass
            self._data = None
