"""Evaluation on a Dask distributed cluster: ``btc learn --cluster tcp://HOST:8786``.

The :class:`~.fitness.Evaluator` hands each batch of cache misses to a *backend*
(:class:`Backend`): a ``map(kind, jobs)`` that plays the jobs and returns their results in
submission order.  Without one it uses its own process pool; :class:`DaskBackend` sends the
batch to the workers of a ``distributed.Client`` instead:

* the task (the level set) is **scattered once** to every worker (``broadcast=True``; a worker
  that joins later fetches it from a peer) and held there by a :class:`Player`, a Dask *actor*
  (one per worker), so a batch ships only the candidate trees;
* a batch is cut into chunks, one per worker thread for a small batch and up to 4 for a
  large one (:func:`chunks_per_thread`), and the client **calls the players directly**
  (client -> worker -> client, no scheduler, no task graph: a Dask task per chunk cost
  20-40 ms a batch, bench/README.md), from its own event loop on the calling thread, each
  chunk as one pickle; :attr:`DaskBackend.PIPELINE` (2) calls are in flight per player, so
  that the next chunk waits on the worker while one plays, and a player takes the next chunk
  as it returns one;
* a ``local:N`` cluster runs with quieter servers (:data:`LOCAL_CONFIG`);
* results come back as **plain records** (a JSON text of numbers, strings, lists) and are
  rebuilt into :class:`~.fitness.Outcome` / :class:`~.fitness.Trace` here, with every type
  checked; a worker's exception comes back as a message, not as a pickled object;
* **faults**: the chunks of a player whose worker dies (or whose actor is lost) go back to the
  queue and the other players take them; when no player is left (the last worker died, the
  scheduler restarted) new players are made on the workers there are, waiting for one if
  needed, and the chunks not yet back are sent again, up to ``retries`` times.  A batch's
  results are stored by the Evaluator only once the whole batch is back, each chunk's once, so
  nothing is lost or counted twice and the episode counts are those of a run on one process.

The cluster must be trusted all the same: Dask itself sends the task graph (the players'
creation, the candidates) and its own error messages as pickles (docs/learning.md, "Learning
on a Dask cluster").
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import functools
import json
import logging
import math
import pickle
import signal
import threading
import time
import traceback
import uuid
from collections.abc import Callable, Coroutine, Iterator
from typing import Any, Protocol

from btc.ast import Leaf, Node
from btc.errors import BTError

from .fitness import Outcome, Task, Trace

__all__ = [
    "Backend",
    "Cluster",
    "ClusterError",
    "DaskBackend",
    "Player",
    "EpisodeFailed",
    "CONNECT_TIMEOUT",
    "RETRIES",
    "chunks_per_thread",
    "decode",
    "encode",
]

#: Seconds to wait for the scheduler before giving up (and for a lost one to come back).
CONNECT_TIMEOUT = 5.0
#: Times a batch is submitted again after a failure Dask did not recover from by itself.
RETRIES = 3
#: Seconds a batch waits for a first worker to join a scheduler that has none.
WORKER_TIMEOUT = 60.0
#: The Dask settings of a ``local:N`` cluster.  Its scheduler, nannies and workers watch
#: themselves many times a second: the workers' statistical profiler every 10 ms, every
#: server's event-loop health check every 20 ms, psutil samples for the dashboard every
#: 500 ms, the memory limits every 100 ms.  Idle, that was 50-80 ms of CPU a second in the
#: client's process (the scheduler and nannies live there) and 27-38 ms in each worker; with
#: these, 10-14 and 4-7 (bench/README.md, issue 15): CPU the episodes need on a busy machine.
#: The health check still warns of a loop blocked for its 3 s limit; a worker is still stopped
#: within half a second of passing its memory limit.
LOCAL_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "500ms",
}
#: Jobs a chunk is given at least before a batch is cut into more than one chunk per worker
#: thread: a chunk costs a call (0.5-0.9 ms of the client's and a worker's time, "per chunk"
#: in bench/README.md) against 0.1-5 ms an episode, so a 200-job chunk spends at most about
#: 5 % of its time on the call.
CHUNK_JOBS = 200
#: Chunks a batch is cut into per worker thread at most (large batches): more than the
#: :attr:`DaskBackend.PIPELINE` in flight, so that a worker that is slower (a busier machine)
#: takes fewer chunks of the batch.
MAX_CHUNKS_PER_THREAD = 4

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
        self._workers: dict[str, int] = {}  # as last asked (see addresses())
        self._asking: Any = None  # the scheduler's answer to come (see addresses())
        self._loop: asyncio.AbstractEventLoop | None = None  # the direct calls' (see run())
        self._pool: Any = None  # their connections to the workers
        self._asked = 0.0
        if address.startswith("local:"):
            count = address.partition(":")[2]
            if not count.isdigit() or int(count) < 1:
                raise ClusterError(
                    f"bad --cluster {address!r}: local:N wants a number of workers N ≥ 1",
                    key="--cluster",
                )
            import dask

            # Quieter servers (LOCAL_CONFIG: read as they start, and handed by the nannies to
            # their worker processes).  Ctrl-C is the client's business (it writes the best
            # tree, as with the pool): worker processes started while SIGINT is ignored keep
            # ignoring it.
            with dask.config.set(LOCAL_CONFIG), _no_sigint():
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
        self.forget_workers()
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

    def addresses(self, *, fresh: bool = False) -> dict[str, int]:
        """The connected workers' addresses and threads.  Once the last answer is a second old
        the scheduler is asked again in the background, and its answer serves the next call
        (a round trip to the scheduler cost a few ms of every batch); the scheduler is waited
        for only when there is no answer yet, or ``fresh``, and then for a first worker if
        there is none."""
        if self._asking is not None and self._asking.done():
            asking, self._asking = self._asking, None
            with contextlib.suppress(Exception):  # the scheduler away: the calls find out
                answer = dict(asking.result())
                if answer:
                    self._workers, self._asked = answer, time.monotonic()
        if self._workers and not fresh:
            if self._asking is None and time.monotonic() - self._asked >= 1.0:
                self._asking = asyncio.run_coroutine_threadsafe(
                    self.client.scheduler.ncores(), self.client.loop.asyncio_loop
                )
            return self._workers
        workers = dict(self.client.nthreads())
        if not workers:
            try:
                self.client.wait_for_workers(1, timeout=self.worker_timeout)
            except (TimeoutError, OSError):
                raise self._no_worker() from None
            workers = dict(self.client.nthreads())
        self._workers, self._asked = workers, time.monotonic()
        return workers

    def forget_workers(self) -> None:
        """Wait for the scheduler's word on the workers at the next :meth:`addresses`."""
        self._workers, self._asking = {}, None

    def run(self, coroutine: Coroutine[Any, Any, Any]) -> Any:
        """Run ``coroutine`` on this thread's own event loop: the direct calls to the workers
        (:meth:`direct`) go from here, not through the client's event-loop thread (a hand-off
        each way that cost about 2 ms of every batch, bench/README.md)."""
        if self._loop is None:
            self._loop = asyncio.new_event_loop()
        task = self._loop.create_task(coroutine)
        try:
            return self._loop.run_until_complete(task)
        except BaseException:  # Ctrl-C: the calls not yet sent are not sent
            task.cancel()
            with contextlib.suppress(BaseException):
                self._loop.run_until_complete(asyncio.wait([task], timeout=2))
            raise

    async def direct(self, address: str) -> Any:
        """An RPC to the worker at ``address`` from :meth:`run`'s loop (the client's TLS
        settings; replies deserialized with msgpack only, as the client's)."""
        if self._pool is None:
            from distributed.core import ConnectionPool

            pool = ConnectionPool(
                deserializers=["msgpack"],
                connection_args=self.client.connection_args,
                timeout=self.timeout,
            )
            await pool.start()
            self._pool = pool
        return self._pool(address)

    async def on_client_loop(self, coroutine: Coroutine[Any, Any, Any]) -> Any:
        """Await, from :meth:`run`'s loop, a coroutine of the client's (scheduler RPCs)."""
        running = asyncio.run_coroutine_threadsafe(coroutine, self.client.loop.asyncio_loop)
        return await asyncio.wrap_future(running)

    def workers(self) -> int:
        """Worker threads connected (see :meth:`addresses`)."""
        return max(1, sum(self.addresses().values()))

    def _no_worker(self) -> ClusterError:
        return ClusterError(
            f"no Dask worker joined the scheduler at {self.address} within "
            f"{self.worker_timeout:g} s (start one with `dask worker {self.address}`)"
        )

    def backend(self, task: Task, **options: Any) -> DaskBackend:
        return DaskBackend(self, task, **options)

    def close(self) -> None:
        try:
            if self._loop is not None:
                loop, self._loop = self._loop, None
                with contextlib.suppress(Exception):
                    if self._pool is not None:
                        loop.run_until_complete(self._pool.close())
                    loop.run_until_complete(loop.shutdown_default_executor())
                self._pool = None
                loop.close()
            self.client.close()
        finally:
            if self.local is not None:
                self.local.close()
                self.local = None

    def __enter__(self) -> Cluster:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Player:
    """A worker's player of chunks (a Dask actor, one per worker and backend): it holds the
    scattered task, so that a call ships only the candidate trees and its reply is text."""

    def __init__(self, task: Task, token: str) -> None:
        self.task = task
        self.token = token

    def play(self, kind: str, jobs: bytes) -> str:
        """Play a chunk: ``jobs`` is the pickle of its list of jobs (from the client, which
        the workers trust as Dask's own messages; one pickle, not Dask's serialization of a
        list, which serializes every item on its own: 3 ms a chunk each way, against
        0.1 ms)."""
        return play_chunk(self.task, self.token, kind, pickle.loads(jobs))


def chunks_per_thread(jobs: int, threads: int) -> int:
    """How many chunks per worker thread a batch of ``jobs`` is cut into: one for a small
    batch (a call per thread, the fewest messages: a 240-episode batch on 2 workers is about
    25 ms, and each further call would add 0.5-0.9 ms), more as the batch grows, at least
    :data:`CHUNK_JOBS` jobs a chunk, up to :data:`MAX_CHUNKS_PER_THREAD` (a large batch is
    balanced between the workers: a player takes the next chunk as it returns one)."""
    return max(1, min(MAX_CHUNKS_PER_THREAD, jobs // (CHUNK_JOBS * max(1, threads))))


class _Lost(Exception):
    """A chunk's call failed: its player is gone (worker lost, actor released, bad reply)."""


class DaskBackend:
    """Plays an Evaluator's batches on a :class:`Cluster` (see the module docstring).

    Counters: ``batches`` sent, ``chunks`` played (``played``: by worker address),
    ``resubmitted`` chunks (sent again after their player was lost)."""

    #: Chunks in flight per player: the next one waits on the worker while one plays, so the
    #: round trip between them is hidden (bench/cluster_scaling.py).
    PIPELINE = 2

    def __init__(
        self,
        cluster: Cluster,
        task: Task,
        *,
        tasks_per_worker: int | None = None,
        on_submit: Callable[[int, list[Any]], None] | None = None,
    ) -> None:
        self.cluster = cluster
        self.task = shippable(task)
        #: Chunks a batch is cut into per worker thread, or None: as many as
        #: :func:`chunks_per_thread` gives for its size.
        self.tasks_per_worker = None if tasks_per_worker is None else max(1, tasks_per_worker)
        self.token = uuid.uuid4().hex
        self.batches = 0
        self.chunks = 0
        self.played: collections.Counter[str] = collections.Counter()
        self.resubmitted = 0
        #: Called with the attempt number and the players' futures once a batch's first chunks
        #: are sent (tests use it to hurt the cluster mid-batch).
        self.on_submit = on_submit
        self._data: Any = None
        self._client: Any = None  # the client the players below belong to
        self._players: dict[str, Any] = {}  # worker address -> the future of its Player actor
        self._made = 0

    @property
    def players(self) -> list[str]:
        """The addresses of the workers that hold a Player of this backend."""
        return sorted(self._players)

    def _scattered(self) -> Any:
        if self._data is None:
            self._data = self.cluster.client.scatter(self.task, broadcast=True, hash=False)
        return self._data

    def _drop(self, address: str) -> None:
        future = self._players.pop(address, None)
        if future is not None:
            with contextlib.suppress(Exception):  # the client may be gone already
                future.release()

    def _ready_players(self) -> dict[str, str]:
        """A Player on every connected worker (made for the workers that have none yet: a
        worker that joins late plays from the next batch on): worker address -> actor key."""
        client = self.cluster.client
        if client is not self._client:  # a new client (the scheduler was lost): start again
            self._players, self._data, self._client = {}, None, client
        workers = self.cluster.addresses()
        for address in list(self._players):
            if address not in workers or self._players[address].status != "finished":
                self._drop(address)
        new = [a for a in workers if a not in self._players]
        if new:
            data = self._scattered()
            for address in new:
                self._made += 1
                self._players[address] = client.submit(
                    Player,
                    data,
                    self.token,
                    actor=True,
                    workers=[address],
                    allow_other_workers=False,
                    pure=False,
                    key=f"btc-player-{self.token}-{self._made}",
                )
            self._await_players(new)
        ready = {a: f.key for a, f in self._players.items() if f.status == "finished"}
        if not ready:
            raise _Lost("no Player could be started on the workers")
        return ready

    def _await_players(self, new: list[str]) -> None:
        """Wait until the new players are up, dropping those whose worker left meanwhile (a
        Player is bound to its worker: it would wait for ever)."""
        distributed = _distributed()
        client = self.cluster.client
        while True:
            pending = [self._players[a] for a in new if a in self._players]
            pending = [f for f in pending if f.status == "pending"]
            if not pending:
                return
            try:
                for _ in distributed.as_completed(pending, loop=client.loop, timeout=1.0):
                    pass
            except TimeoutError:
                workers = self.cluster.addresses(fresh=True)
                for address in new:
                    if address not in workers:
                        self._drop(address)

    async def _play(
        self,
        players: dict[str, str],
        kind: str,
        chunks: list[list[Job]],
        todo: list[int],
        replies: dict[int, Any],
        on_submit: Callable[[], None] | None = None,
    ) -> list[str]:
        """Send the chunks ``todo`` to the players, each taking the next chunk as it returns
        one, :data:`PIPELINE` in flight each; a chunk whose player is lost goes back to the
        queue for the others.  The replies land in ``replies``; returns the lost players."""
        cluster = self.cluster
        queue = collections.deque(todo)
        lost: list[str] = []
        in_flight = 0
        changed = asyncio.Event()  # a call ended: a chunk may be back in the queue

        async def feed(address: str, key: str) -> None:
            nonlocal in_flight
            while True:
                if not queue:
                    if not in_flight:
                        return
                    changed.clear()
                    await changed.wait()
                    continue
                if address in lost:
                    return
                i = queue.popleft()
                in_flight += 1
                try:
                    rpc = await cluster.direct(address)
                    reply = await rpc.actor_execute(
                        actor=key,
                        function="play",
                        args=[kind, pickle.dumps(chunks[i], protocol=pickle.HIGHEST_PROTOCOL)],
                        kwargs={},
                    )
                    if not isinstance(reply, dict) or reply.get("status") != "OK":
                        raise _Lost(f"a Player replied {str(reply)[:200]}")
                except BaseException:  # lost worker, released actor, cancelled by watch()
                    queue.appendleft(i)
                    self.resubmitted += 1
                    if address not in lost:
                        lost.append(address)
                        # Its other feeders stop too: a new connection to a dead worker
                        # would be retried for the connect timeout.
                        for other, at in feeders.items():
                            if at == address and other is not asyncio.current_task():
                                other.cancel()
                    return
                else:
                    replies[i] = reply["result"]
                    self.chunks += 1
                    self.played[address] += 1
                finally:
                    in_flight -= 1
                    changed.set()

        # The players' first calls before their second ones: a feeder takes its chunk as it
        # starts, and a batch of one chunk per player would otherwise all go to the first.
        feeders = {
            asyncio.ensure_future(feed(address, key)): address
            for _ in range(self.PIPELINE)
            for address, key in players.items()
        }

        async def watch() -> None:
            # A worker that hangs closes no connection: stop the feeders of any worker the
            # scheduler no longer lists, and give up when none is left for worker_timeout.
            alone_since: float | None = None
            while True:
                await asyncio.sleep(1.0)
                try:
                    workers = await cluster.on_client_loop(cluster.client.scheduler.ncores())
                except Exception:  # noqa: BLE001 (the scheduler is away: the feeders decide)
                    continue
                for feeder, address in feeders.items():
                    if address not in workers:
                        feeder.cancel()
                if workers:
                    alone_since = None
                elif alone_since is None:
                    alone_since = time.monotonic()
                elif time.monotonic() - alone_since > cluster.worker_timeout:
                    for feeder in feeders:
                        feeder.cancel()

        watcher = asyncio.ensure_future(watch())
        try:
            if on_submit is not None:  # in a thread, while the chunks play
                await asyncio.get_running_loop().run_in_executor(None, on_submit)
            await asyncio.gather(*feeders, return_exceptions=True)
        finally:
            watcher.cancel()
            for feeder in feeders:
                feeder.cancel()
        return lost

    def map(self, kind: str, jobs: list[Job]) -> list[Any]:
        """The results of ``jobs`` in submission order."""
        self.batches += 1
        replies: dict[int, Any] = {}
        chunks: list[list[Job]] = []
        last = ""
        for attempt in range(self.cluster.retries + 1):
            try:
                players = self._ready_players()
                if not chunks:
                    threads = max(1, sum(self.cluster.addresses().values()))
                    per_thread = self.tasks_per_worker or chunks_per_thread(len(jobs), threads)
                    size = max(1, math.ceil(len(jobs) / (per_thread * threads)))
                    chunks = [jobs[i : i + size] for i in range(0, len(jobs), size)]
                todo = [i for i in range(len(chunks)) if i not in replies]
                # The players are called directly (client -> worker -> client, as the process
                # pool's pipes): a Dask task per chunk would go through the scheduler both
                # ways and cost 20-40 ms a batch (bench/README.md, issue 15).
                hook = None
                if self.on_submit is not None:
                    hook = functools.partial(self.on_submit, attempt, list(self._players.values()))
                lost = self.cluster.run(self._play(players, kind, chunks, todo, replies, hook))
                for address in lost:
                    self._drop(address)
                if lost:
                    self.cluster.forget_workers()  # a lost worker's address: ask again
                if len(replies) == len(chunks):
                    break
                raise _Lost(f"{len(chunks) - len(replies)} chunks lost with their players")
            except (ClusterError, EpisodeFailed):
                raise
            except Exception as e:  # noqa: BLE001 (Dask's failures: lost worker, scheduler, data)
                last = f"{type(e).__name__}: {e}"
                self._data = None  # the scattered copy may be gone too: send it again
                self.cluster.reconnect()
        else:
            raise ClusterError(
                f"a batch failed {self.cluster.retries + 1} times on the Dask cluster at "
                f"{self.cluster.address} ({last})"
            )
        return [
            result
            for i in range(len(chunks))
            for result in self._records(kind, replies[i], len(chunks[i]))
        ]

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
        for address in list(self._players):
            self._drop(address)
        if self._data is not None:
            try:
                self._data.release()
            except Exception:  # noqa: BLE001 (the client may be closed already)
                pass
            self._data = None
