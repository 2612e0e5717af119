"""Where a campaign's cases run: a local process pool (`--jobs N`) or Ray (`--executor ray`).

Each case is a picklable dict handed to a top-level function; the results come back in the
cases' order whatever finished first, so a campaign's output is the same for any --jobs and
either executor. Ray: `ray.init` on this machine (loopback only, no dashboard, no usage
reporting) when no --address is given, and shut down after; an existing cluster otherwise
(`ray start --head` on one host, `ray start --address HEAD:6379` on the others).
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from lc_ros.config_io import ConfigError

from paretolane.experiments.common import Progress

EXECUTORS = ("pool", "ray")


def on_one_thread(function: Callable[[dict], dict], task: dict) -> dict:
    """function(task) on one numba thread: a worker among several is the campaign's parallelism
    (threads inside each would only contend for the same cores; the results are the same)."""
    from vehicle_sim.numba_threads import threads

    with threads(1):
        return function(task)


def run_tasks(
    function: Callable[[dict], dict],
    tasks: list[dict],
    executor: str = "pool",
    jobs: int = 1,
    address: str | None = None,
    label: Callable[[dict, dict], str] = lambda task, result: str(task.get("id", "")),
    on_result: Callable[[dict, object], None] = lambda task, result: None,
    fresh_process: bool = False,
    on_crash: Callable[[dict, str], None] | None = None,
) -> list[dict]:
    """function(task) for every task, results in task order, with one progress line or bar;
    `on_result(task, result)` as each one comes in (a campaign stores it at once: a kill
    loses only the cases still running). `fresh_process`: each task in a process of its own
    (libsumo is not safe to start again in a process that ran another network: it crashed so).
    A worker that dies (a crash in native code) is a ConfigError naming its task (the finished
    ones are kept); with `on_crash` and `fresh_process` it is `on_crash(task, cause)` instead,
    its result None, and the other tasks go on."""
    if not tasks:
        return []
    if executor == "ray":
        return _run_on_ray(function, tasks, jobs, address, label, on_result, fresh_process, on_crash)
    if fresh_process:
        return _each_in_own_process(function, tasks, jobs, label, on_result, on_crash)
    results: list[dict | None] = [None] * len(tasks)
    bar = Progress(len(tasks))
    if jobs == 1:
        for k, task in enumerate(tasks):
            results[k] = function(task)
            on_result(task, results[k])
            bar.step(label(task, results[k]))
        return results
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(on_one_thread, function, task): k for k, task in enumerate(tasks)}
        try:
            for done, future in enumerate(as_completed(futures), start=1):
                k = futures[future]
                try:
                    results[k] = future.result()
                except BrokenProcessPool:
                    raise ConfigError(
                        f"a worker process died running {tasks[k].get('id', k)} (a crash in native code); "
                        f"the {done - 1} cases that ended are kept: run again to resume"
                    ) from None
                on_result(tasks[k], results[k])
                bar.step(label(tasks[k], results[k]))
        except BaseException:  # a failed case or Ctrl-C: stop now, not after every queued case has run
            pool.shutdown(wait=True, cancel_futures=True)
            raise
    return results


def _in_child(function, task: dict, sender) -> None:
    """A task's process: its result (or its exception) sent back to the campaign."""
    try:
        sender.send(("result", on_one_thread(function, task)))
    except BaseException as error:  # (Ctrl-C too: the campaign stops every task then)
        sender.send(("error", error))
    finally:
        sender.close()


def crash_cause(exit_code: int) -> str:
    """How a task's process ended without its result, in words (a negative code: the signal)."""
    if exit_code < 0:
        try:
            return f"killed by {signal.Signals(-exit_code).name}"
        except ValueError:
            return f"killed by signal {-exit_code}"
    return f"exited with status {exit_code} before its result"


def _each_in_own_process(function, tasks, jobs: int, label, on_result, on_crash) -> list:
    """Every task in a process of its own, `jobs` at a time; a process that dies is known by its
    own exit (a pool cannot tell which of its running tasks broke it)."""
    import multiprocessing
    from multiprocessing.connection import wait

    results: list = [None] * len(tasks)
    bar, queue, running = Progress(len(tasks)), list(range(len(tasks))), {}
    try:
        while queue or running:
            while queue and len(running) < jobs:
                k = queue.pop(0)
                receiver, sender = multiprocessing.Pipe(duplex=False)
                process = multiprocessing.Process(target=_in_child, args=(function, tasks[k], sender), daemon=True)
                process.start()
                sender.close()  # (the child's end: the receiver sees EOF once the child is gone)
                running[k] = (process, receiver)
            wait([receiver for _, receiver in running.values()])
            for k in [k for k, (_, receiver) in running.items() if receiver.poll()]:
                process, receiver = running.pop(k)
                try:
                    kind, payload = receiver.recv()
                except EOFError:  # gone without a word: native code crashed it
                    process.join()
                    cause = crash_cause(process.exitcode)
                    if on_crash is None:
                        raise ConfigError(
                            f"a worker process died running {tasks[k].get('id', k)} ({cause}: a crash in native "
                            f"code); the cases that ended are kept: run again to resume"
                        ) from None
                    on_crash(tasks[k], cause)
                    bar.step(f"{tasks[k].get('id', k)}: {cause}")
                    continue
                process.join()
                if kind == "error":
                    raise payload
                results[k] = payload
                on_result(tasks[k], payload)
                bar.step(label(tasks[k], payload))
    finally:  # a failed case or Ctrl-C: the others stop now
        for process, _ in running.values():
            process.terminate()
            process.join()
    return results


def _check_reachable(address: str, timeout: float = 5.0) -> None:
    """ConfigError unless a TCP connection to HOST:PORT (a Ray head's GCS port) opens: Ray
    itself retries an unreachable address for minutes."""
    import socket

    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise ConfigError(f"--address {address!r}: expected HOST:PORT of a Ray head, e.g. 10.0.0.5:6379")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as error:
        raise ConfigError(f"--address {address}: no Ray head answers there ({error.strerror or error})") from None


def _run_on_ray(function, tasks, jobs: int, address, label, on_result, fresh_process=False, on_crash=None) -> list:
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage report leaves this machine
    import ray

    if address:
        _check_reachable(address)
    try:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:  # a private instance on loopback, stopped below
            ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False, _node_ip_address="127.0.0.1")
    except (ConnectionError, RuntimeError, ValueError) as error:
        where = f"--address {address}" if address else "a local Ray"
        raise ConfigError(f"{where}: cannot start or join Ray ({type(error).__name__}: {error})") from None
    try:
        remote = ray.remote(max_calls=1)(on_one_thread) if fresh_process else ray.remote(on_one_thread)
        refs = [remote.remote(function, task) for task in tasks]
        index = {ref: k for k, ref in enumerate(refs)}
        pending, bar, results = list(refs), Progress(len(tasks)), [None] * len(tasks)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            k = index[ready[0]]
            try:
                result = ray.get(ready[0])
            except ray.exceptions.WorkerCrashedError:  # (after Ray's own retries)
                if on_crash is None:
                    raise ConfigError(
                        f"a Ray worker died running {tasks[k].get('id', k)}; run again to resume"
                    ) from None
                on_crash(tasks[k], "its Ray worker crashed")
                bar.step(f"{tasks[k].get('id', k)}: its Ray worker crashed")
                continue
            results[k] = result
            on_result(tasks[k], result)
            bar.step(label(tasks[k], result))
        return results
    finally:
        ray.shutdown()
