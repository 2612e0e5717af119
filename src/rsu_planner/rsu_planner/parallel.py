"""A population's evaluation split across processes: warm workers take a share of every batch.

NSGA-II evaluates one population per generation, and at the planner's batch size numpy's
per-call cost dominates, so a batch of 30 costs about two thirds of a batch of 60; with a
second core idle while the planner plans, evaluating half the batch in a worker process
shortens every generation. The rows of an evaluation are independent (every kernel works
row by row), so the split result equals the whole one bit for bit (tested).

The workers are started once (spawned, so they share nothing with the parent but what is
sent) and kept warm; each plan sends them its state and settings once. A worker exits
when its pipe closes, so it never outlives the process that started it.
"""

from __future__ import annotations

import multiprocessing
import signal
from multiprocessing.connection import Connection

import numpy as np

from rsu_planner.evaluation import evaluate
from rsu_planner.state import PlanningState
from vehicle_sim import kernels

MAX_PROCESSES = 16


def _evaluated(state: PlanningState, decisions: np.ndarray, settings: dict) -> tuple[np.ndarray, np.ndarray]:
    result = evaluate(state, decisions, settings)
    return result.objectives, result.constraints


def _serve(connection: Connection) -> None:
    """Worker loop: ("bind", state, settings) keeps a problem; ("evaluate", decisions) answers (F, G)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the parent stops us
    kernels.warm_up()  # compiled before the first batch comes
    state = settings = None
    while True:
        try:
            request = connection.recv()
        except (EOFError, OSError):  # the parent has gone
            return
        if request[0] == "bind":
            _, state, settings = request
        elif request[0] == "evaluate":
            connection.send(_evaluated(state, request[1], settings))
        else:
            return


class SplitEvaluator:
    """Objectives and constraints of a batch, its rows shared between this process and workers."""

    def __init__(self, processes: int):
        if not 1 <= processes <= MAX_PROCESSES:
            raise ValueError(f"processes {processes} out of range; allowed [1, {MAX_PROCESSES}]")
        context = multiprocessing.get_context("spawn")
        self._connections: list[Connection] = []
        self._workers = []
        for _ in range(processes - 1):
            parent_end, child_end = context.Pipe()
            worker = context.Process(target=_serve, args=(child_end,), daemon=True)
            worker.start()
            child_end.close()
            self._connections.append(parent_end)
            self._workers.append(worker)
        self._broken: set[Connection] = set()
        self.state: PlanningState | None = None
        self.settings: dict | None = None

    @property
    def processes(self) -> int:
        return len(self._workers) + 1

    def bind(self, state: PlanningState, settings: dict) -> None:
        """The problem the next evaluations are for (sent to every worker once)."""
        self.state, self.settings = state, settings
        for connection in self._connections:
            self._send(connection, ("bind", state, settings))
        self._drop_broken()

    def __call__(self, decisions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(objectives (N, 2), constraints (N, C)) of decisions (N, 4), as `evaluate` gives them.

        A worker that has gone (killed, crashed) is dropped and its share evaluated here:
        the result is the same, only slower.
        """
        shares = np.array_split(decisions, max(1, min(self.processes, len(decisions))))  # none of them empty
        helpers = self._connections[: len(shares) - 1]
        sent = [
            self._send(connection, ("evaluate", share)) for connection, share in zip(helpers, shares[1:], strict=True)
        ]
        parts = [self._local(shares[0])]
        for connection, share, ok in zip(helpers, shares[1:], sent, strict=True):
            answer = self._receive(connection) if ok else None
            parts.append(self._local(share) if answer is None else answer)
        self._drop_broken()
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])

    def _local(self, decisions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _evaluated(self.state, decisions, self.settings)

    def _send(self, connection: Connection, message: tuple) -> bool:
        try:
            connection.send(message)
            return True
        except (BrokenPipeError, EOFError, OSError):
            self._broken.add(connection)
            return False

    def _receive(self, connection: Connection):
        try:
            return connection.recv()
        except (EOFError, OSError):
            self._broken.add(connection)
            return None

    def _drop_broken(self) -> None:
        for connection in self._broken:
            index = self._connections.index(connection)
            connection.close()
            self._workers.pop(index).join(timeout=1.0)
            self._connections.pop(index)
        self._broken.clear()

    def close(self) -> None:
        for connection in self._connections:
            connection.close()
        for worker in self._workers:
            worker.join(timeout=5.0)
            if worker.is_alive():
                worker.kill()
                worker.join()
        self._connections, self._workers = [], []

    def __enter__(self) -> SplitEvaluator:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
