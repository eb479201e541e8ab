"""Where episodes run: in this process, in a local process pool, or as Ray tasks.

An episode task carries the scenario VALUE (a :class:`~optisight.scenarios.scenario.Scenario`
is plain data and pickles), the seed and the :class:`RunConfig`; a worker never looks a scenario
up by id, so a scenario read from a file runs the same in every worker. Every executor hands
each finished :class:`EpisodeRecord` to a callback in the parent process as soon as it arrives,
so that the caller can append it to ``results.jsonl`` at once.

* ``local`` with ``workers == 1``: in this process, one episode after the other.
* ``local`` with ``workers > 1``: that many ``spawn``-ed worker processes, one episode per task,
  ``MUJOCO_GL=egl`` set before anything imports MuJoCo. A worker that dies (a segfault in a
  driver) yields an error record for its episode and is replaced; ^C terminates the workers.
* ``ray``: one Ray task per episode (``num_cpus=1``, no retries, so no episode runs twice).
  With a remote cluster the episode folders are written on the worker's machine: put the output
  folder on a shared file system (records always come back to the parent).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import os
import signal
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import TYPE_CHECKING, Any

from optisight.errors import ConfigError, MissingExtraError
from optisight.evaluation.atomic import atomic_dir
from optisight.evaluation.config import RunConfig
from optisight.evaluation.lifeline import die_with_parent
from optisight.evaluation.records import EpisodeRecord, config_hash
from optisight.perception.base import backend_is_oracle

if TYPE_CHECKING:
    from optisight.scenarios.scenario import Scenario

log = logging.getLogger(__name__)

EXECUTORS: tuple[str, ...] = ("local", "ray")
"""Executor names accepted by :func:`make_executor`."""

RAY_OBJECT_STORE_BYTES = 256 * 1024**2
"""Object store of a local Ray instance (records are small; Ray's default earmarks 30 % RAM)."""

ArtefactHook = Callable[[EpisodeRecord, list[dict[str, Any]], Path], dict[str, str]]
"""``(record, trace events, episode folder) -> {artefact name: relative path}``."""


@dataclass(frozen=True)
class EpisodeTask:
    """One episode to run.

    Attributes:
        scenario: The scenario (shipped to the worker as it is).
        seed: The run seed.
        config: The run configuration.
        episode_dir: The episode's output folder.
        on_end: Artefact hook passed to ``EpisodeHooks(on_end=...)``; must be a module-level
            function so that it pickles.
    """

    scenario: Scenario
    seed: int
    config: RunConfig
    episode_dir: Path
    on_end: ArtefactHook | None = None

    @property
    def scenario_id(self) -> str:
        """The scenario's id."""
        return self.scenario.id

    @property
    def category(self) -> str:
        """The scenario's category name."""
        return self.scenario.category.value

    @property
    def key(self) -> tuple[str, int]:
        """``(scenario_id, seed)``."""
        return (self.scenario_id, self.seed)


def error_record(task: EpisodeTask, error: str) -> EpisodeRecord:
    """A record for an episode that produced none (its worker died, its scenario failed)."""
    cfg = task.config
    try:
        cfg = cfg.resolved()
        oracle = backend_is_oracle(cfg.grounder) or backend_is_oracle(cfg.fallback_grounder)
    except ConfigError:  # an unknown backend name: the error being recorded says so
        oracle = False
    identity = cfg.identity()
    return EpisodeRecord(
        scenario_id=task.scenario_id,
        category=task.category,
        seed=task.seed,
        config=identity,
        config_hash=config_hash(identity),
        agent=cfg.agent,
        grounder=cfg.grounder,
        grounder_is_oracle=oracle,
        reasoner=cfg.reasoner,
        used_vlm=False,
        metrics=None,
        error=error,
    )


def execute_episode(task: EpisodeTask) -> str:
    """Run one task and return its record as one line of JSON (what workers send back).

    Never raises for a failing episode: failures become error records.
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        from optisight.evaluation.runner import EpisodeHooks, run_episode

        hooks = EpisodeHooks(on_end=task.on_end)
        with atomic_dir(task.episode_dir) as partial:  # appears only when complete
            record = run_episode(task.scenario, task.seed, task.config, partial, hooks)
    except Exception:  # one failing episode must not stop the others
        record = error_record(task, traceback.format_exc())
    return record.to_json()


RecordSink = Callable[[EpisodeRecord], None]


def _decode(line: str) -> EpisodeRecord:
    import json

    return EpisodeRecord.from_dict(json.loads(line))


def run_inline(tasks: Sequence[EpisodeTask], on_record: RecordSink) -> None:
    """Run the tasks one after the other in this process."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    for task in tasks:
        on_record(_decode(execute_episode(task)))


def _worker_main(conn: Connection, render_threads: int, parent_pid: int) -> None:
    """A pool worker: receive a task, send back its record line, until ``None`` arrives."""
    die_with_parent(parent_pid)  # never outlive a kill -9 of the parent
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles ^C and terminates us
    os.environ.setdefault("MUJOCO_GL", "egl")
    # Mesa's CPU rasterizer (llvmpipe) starts one thread per core in every process; with several
    # workers that oversubscribes the cores. Read when the first GL context is made.
    os.environ.setdefault("LP_NUM_THREADS", str(render_threads))
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        conn.send(execute_episode(task))


class _Worker:
    """One spawned worker process and the task it is running."""

    def __init__(self, ctx: Any, render_threads: int) -> None:
        self.conn, child = ctx.Pipe(duplex=True)
        self.process = ctx.Process(
            target=_worker_main, args=(child, render_threads, os.getpid()), daemon=True
        )
        self.process.start()
        child.close()
        self.task: EpisodeTask | None = None

    def give(self, task: EpisodeTask) -> bool:
        """Send a task; False if the worker is gone (the caller replaces it)."""
        if not self.process.is_alive():
            return False
        try:
            self.conn.send(task)
        except (BrokenPipeError, OSError):
            return False
        self.task = task
        return True

    def stop(self, *, force: bool) -> None:
        if not force and self.process.is_alive():
            with contextlib.suppress(BrokenPipeError, OSError):
                self.conn.send(None)
            self.process.join(timeout=5.0)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(timeout=5.0)
        self.conn.close()


def run_process_pool(tasks: Sequence[EpisodeTask], on_record: RecordSink, workers: int) -> None:
    """Run the tasks in ``workers`` spawned processes, one episode per task.

    A ``KeyboardInterrupt`` terminates the workers (their episodes are lost, finished ones are
    already delivered) and propagates.
    """
    os.environ.setdefault("MUJOCO_GL", "egl")  # inherited by spawned children
    ctx = mp.get_context("spawn")
    queue = list(tasks)[::-1]
    n = max(1, min(workers, len(queue)))
    threads = max(1, (os.cpu_count() or 1) // n)
    pool = [_Worker(ctx, threads) for _ in range(n)]
    force = True

    def feed(i: int) -> None:
        """Give worker ``i`` the next task, replacing it once if it died while idle."""
        if not queue:
            return
        task = queue.pop()
        if not pool[i].give(task):
            pool[i].stop(force=True)
            pool[i] = _Worker(ctx, threads)
            if not pool[i].give(task):
                on_record(error_record(task, "could not start a worker process"))

    try:
        for i in range(len(pool)):
            feed(i)
        while any(w.task is not None for w in pool):
            busy = [w for w in pool if w.task is not None]
            ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy]))
            for i, w in enumerate(pool):
                if w.task is None or not ({w.conn, w.process.sentinel} & ready):
                    continue
                task, line = w.task, None
                try:
                    if w.conn.poll():
                        line = w.conn.recv()
                except (EOFError, OSError):
                    line = None
                w.task = None
                if line is None:
                    w.process.join(timeout=5.0)  # the pipe may close before the exit code is set
                    code = w.process.exitcode
                    log.error("worker died (exit code %s) running %s seed %d", code, *task.key)
                    on_record(error_record(task, f"worker process died (exit code {code})"))
                    w.stop(force=True)
                    pool[i] = _Worker(ctx, threads)
                else:
                    on_record(_decode(line))
                feed(i)
        force = False
    finally:
        for w in pool:
            w.stop(force=force)


def run_ray(
    tasks: Sequence[EpisodeTask],
    on_record: RecordSink,
    workers: int,
    address: str | None = None,
) -> None:
    """Run the tasks as Ray tasks on a local instance (``workers`` CPUs) or at ``address``.

    Raises:
        MissingExtraError: If ray is not installed.
    """
    os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # bind to loopback
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        import ray
    except ImportError:
        raise MissingExtraError("ray", "the ray executor (--executor ray)") from None

    started = False
    if not ray.is_initialized():
        runtime_env = {"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}}
        if address:
            ray.init(address=address, runtime_env=runtime_env, log_to_driver=False)
        else:
            ray.init(
                num_cpus=max(1, workers),
                include_dashboard=False,
                object_store_memory=RAY_OBJECT_STORE_BYTES,
                runtime_env=runtime_env,
                log_to_driver=False,
            )
        started = True
    remote = ray.remote(num_cpus=1, max_retries=0)(execute_episode)
    pending = {remote.remote(t): t for t in tasks}
    try:
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                task = pending.pop(ref)
                try:
                    on_record(_decode(ray.get(ref)))
                except ray.exceptions.RayError as exc:
                    log.error("ray task %s seed %d failed: %s", *task.key, exc)
                    on_record(error_record(task, f"ray task failed: {exc}"))
    except KeyboardInterrupt:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started:
            ray.shutdown()


def make_executor(
    name: str, workers: int, ray_address: str | None = None
) -> Callable[[Sequence[EpisodeTask], RecordSink], None]:
    """The executor function ``run(tasks, on_record)`` for a name in :data:`EXECUTORS`."""
    if workers < 1:
        raise ConfigError(f"workers must be at least 1, got {workers}")
    if name == "local":
        if workers == 1:
            return run_inline
        return lambda tasks, sink: run_process_pool(tasks, sink, workers)
    if name == "ray":
        return lambda tasks, sink: run_ray(tasks, sink, workers, ray_address)
    raise ConfigError(f"unknown executor {name!r}; choose one of: {', '.join(EXECUTORS)}")
