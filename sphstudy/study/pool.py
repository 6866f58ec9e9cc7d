"""A local process pool in which a worker that dies takes down only the case it ran.

``concurrent.futures.ProcessPoolExecutor`` marks the whole pool broken when one worker
dies (the out-of-memory killer, a segfault, ``kill -9``): every pending and running
future fails with ``BrokenProcessPool``, cases that never started included. Here each
worker has its own pipe, so the parent knows which task a dead worker held. That task
is run again once (:attr:`Pool.retries`) on a fresh worker (a case resumes from its
restart dump), then fails with :class:`WorkerDied` naming the signal or exit code; the
other workers and the queued tasks go on.

A worker stopped by SIGINT or SIGTERM while running a task reports
:class:`~sphstudy.signals.Interrupted` for it: the batch scheduler is ending the job,
so the caller stops too. :meth:`Pool.shutdown` passes a signal on to the busy workers
and waits for them to finish their step and dump.
"""

from __future__ import annotations

import collections
import multiprocessing
import os
import pickle
import signal
import threading
from concurrent.futures import Future
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any, Callable

from .. import signals

__all__ = ["Pool", "WorkerDied"]

#: How long shutdown waits for busy workers to finish their step and dump (seconds).
SHUTDOWN_WAIT = 120.0


class WorkerDied(Exception):
    """The worker process running a task ended without an answer."""

    def __init__(self, exitcode: int | None, attempts: int):
        self.exitcode, self.attempts = exitcode, attempts
        super().__init__(f"worker process {describe_exit(exitcode)} "
                         f"({attempts} attempt{'s' * (attempts > 1)})")

    def __reduce__(self):
        return (type(self), (self.exitcode, self.attempts))


def describe_exit(exitcode: int | None) -> str:
    """``killed by signal 9 (SIGKILL)`` or ``exited with code 3``."""
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = "unknown"
        return f"killed by signal {-exitcode} ({name})"
    return f"exited with code {exitcode}"


def _serve(conn: Connection) -> None:
    """A worker's loop: run each ``(fn, args)`` received and send back its outcome."""
    try:
        with signals.raising():  # SIGTERM while idle: leave quietly
            while True:
                task = conn.recv()
                if task is None:
                    return
                fn, args = task
                try:
                    _send(conn, "result", fn(*args))
                except KeyboardInterrupt as exc:
                    conn.send(("interrupted", getattr(exc, "signum", signal.SIGINT)))
                    return
                except Exception as exc:  # noqa: BLE001 -- the task's outcome, for its caller
                    _send(conn, "raised", exc)
    except (KeyboardInterrupt, EOFError, BrokenPipeError):
        return


def _send(conn: Connection, kind: str, value: Any) -> None:
    """Send an outcome; one that cannot be pickled goes as a RuntimeError saying what it was
    (pickling fails before anything is sent)."""
    try:
        conn.send((kind, value))
    except (pickle.PicklingError, TypeError, AttributeError) as exc:
        conn.send(("raised", RuntimeError(f"unpicklable {kind} {value!r}: {exc}")))


@dataclass
class _Task:
    future: Future
    fn: Callable[..., Any]
    args: tuple[Any, ...]
    started: bool = False  # its future is running
    attempts: int = 0  # times sent to a worker


class _Worker:
    def __init__(self, context: Any):
        self.conn, child = context.Pipe()
        self.process = context.Process(target=_serve, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.task: _Task | None = None


class Pool:
    """Up to `workers` spawned processes running submitted tasks, each a
    ``concurrent.futures.Future``; a task whose worker dies is retried `retries` times."""

    def __init__(self, workers: int, retries: int = 1):
        self.workers, self.retries = workers, retries
        self._context = multiprocessing.get_context("spawn")
        self._queue: collections.deque[_Task] = collections.deque()
        self._idle: list[_Worker] = []
        self._busy: list[_Worker] = []
        self._lock = threading.Lock()
        self._wake_read, self._wake_write = os.pipe()
        self._closing = False
        self._thread = threading.Thread(target=self._manage, name="sphstudy-pool", daemon=True)
        self._thread.start()

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future:
        """Queue ``fn(*args)``; `fn` and `args` must be picklable."""
        future: Future = Future()
        with self._lock:
            if self._closing:
                raise RuntimeError("the pool is shut down")
            self._queue.append(_Task(future, fn, args))
        self._wake()
        return future

    def shutdown(self, signum: int | None = None) -> None:
        """Cancel the queued tasks and stop. With `signum`, busy workers are sent it and
        waited for (each finishes its step and dumps); without, they finish their task."""
        with self._lock:
            self._closing = True
            for task in self._queue:
                if not task.started:
                    task.future.cancel()
                else:  # its future is running already
                    task.future.set_exception(RuntimeError("the pool was shut down before "
                                                           "the task's retry"))
            self._queue.clear()
            busy = list(self._busy)
        if signum is not None:
            for worker in busy:
                if worker.process.pid is not None:
                    try:
                        os.kill(worker.process.pid, signum)
                    except ProcessLookupError:
                        pass
        self._wake()
        self._thread.join(SHUTDOWN_WAIT)
        if self._thread.is_alive():  # the wait ran out: the workers go, the thread with them
            for worker in self._idle + self._busy:
                worker.process.kill()
            self._thread.join()
        os.close(self._wake_read)
        os.close(self._wake_write)

    # --- the manager thread ----------------------------------------------------------

    def _wake(self) -> None:
        os.write(self._wake_write, b"x")

    def _manage(self) -> None:
        try:
            self._serve_tasks()
        except BaseException as exc:  # a bug here must not leave callers waiting forever
            with self._lock:
                self._closing = True
                for task in [*self._queue, *(w.task for w in self._busy if w.task)]:
                    if not task.future.done():
                        task.future.set_exception(RuntimeError(f"the pool failed: {exc!r}"))
                self._queue.clear()
            raise

    def _serve_tasks(self) -> None:
        while True:
            with self._lock:
                self._start_tasks()
                if self._closing and not self._busy:
                    break
                waitables = [self._wake_read]
                for worker in self._busy:
                    waitables += [worker.conn, worker.process.sentinel]
            ready = wait(waitables)
            if self._wake_read in ready:
                os.read(self._wake_read, 4096)
            with self._lock:
                for worker in list(self._busy):
                    if worker.conn in ready or worker.process.sentinel in ready:
                        self._answer(worker)
        for worker in self._idle:
            try:
                worker.conn.send(None)
            except OSError:
                pass
            worker.process.join(5.0)
        self._idle.clear()

    def _start_tasks(self) -> None:
        while self._queue and not self._closing:
            if not self._idle and len(self._busy) >= self.workers:
                return
            task = self._queue.popleft()
            if not task.started:
                if not task.future.set_running_or_notify_cancel():
                    continue  # cancelled while queued
                task.started = True
            worker = self._idle.pop() if self._idle else _Worker(self._context)
            try:
                worker.conn.send((task.fn, task.args))
            except OSError:  # an idle worker that has left (Ctrl-C, SIGTERM): replace it
                worker.process.join(5.0)
                self._queue.appendleft(task)
                continue
            task.attempts += 1
            worker.task = task
            self._busy.append(worker)

    def _answer(self, worker: _Worker) -> None:
        """Settle the task of a worker that answered or died."""
        task = worker.task
        message = None
        try:
            if worker.conn.poll():
                message = worker.conn.recv()
        except (EOFError, OSError):
            message = None
        if message is None and worker.process.is_alive():
            return  # woken by a partial message: wait for the rest
        self._busy.remove(worker)
        worker.task = None
        if message is None:  # died without an answer
            worker.process.join()
            if task.attempts <= self.retries and not self._closing:
                self._queue.appendleft(task)
            else:
                task.future.set_exception(WorkerDied(worker.process.exitcode, task.attempts))
            return
        kind, value = message
        if kind == "result":
            task.future.set_result(value)
            self._idle.append(worker)
        elif kind == "raised":
            task.future.set_exception(value)
            self._idle.append(worker)
        else:  # interrupted: the worker has left
            task.future.set_exception(signals.Interrupted(value))
            worker.process.join(5.0)
