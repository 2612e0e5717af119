"""A campaign's tasks in processes of their own (`fresh_process`): a task whose process dies (as
libsumo's segfault kills it) is named with how it died, and with `on_crash` the others go on."""

from __future__ import annotations

import os
import signal

import pytest
from lc_ros.config_io import ConfigError
from paretolane.experiments.executors import crash_cause, run_tasks


def _dies_on_two(task: dict) -> dict:
    if task["k"] == 2:
        os.kill(os.getpid(), signal.SIGSEGV)  # what a crash in native code does to the process
    if task["k"] == 3:
        os._exit(7)  # gone without its result, not by a signal
    return {"k": task["k"], "pid": os.getpid()}


def _fails_on_one(task: dict) -> dict:
    if task["k"] == 1:
        raise ValueError("a bug in case 1")
    return {"k": task["k"]}


def test_a_crashed_task_is_named_and_the_others_go_on():
    tasks = [{"id": f"case-{k}", "k": k} for k in range(6)]
    crashed, stored = {}, []
    results = run_tasks(_dies_on_two, tasks, "pool", 2, fresh_process=True,
                        on_result=lambda task, result: stored.append(task["id"]),
                        on_crash=lambda task, cause: crashed.setdefault(task["id"], cause))  # fmt: skip
    assert crashed == {"case-2": "killed by SIGSEGV", "case-3": "exited with status 7 before its result"}
    assert [r and r["k"] for r in results] == [0, 1, None, None, 4, 5]  # in the tasks' order
    assert sorted(stored) == ["case-0", "case-1", "case-4", "case-5"]
    assert len({r["pid"] for r in results if r} | {os.getpid()}) == 5  # each in a process of its own


def test_without_on_crash_a_crash_is_one_error_naming_the_task():
    tasks = [{"id": f"case-{k}", "k": k} for k in (0, 2)]
    with pytest.raises(ConfigError, match=r"died running case-2 \(killed by SIGSEGV: a crash in native code\)"):
        run_tasks(_dies_on_two, tasks, "pool", 1, fresh_process=True)


def test_a_tasks_exception_is_raised_as_itself():
    with pytest.raises(ValueError, match="a bug in case 1"):
        run_tasks(_fails_on_one, [{"k": k} for k in range(4)], "pool", 2, fresh_process=True)


def test_the_cause_in_words():
    assert crash_cause(-signal.SIGKILL) == "killed by SIGKILL"
    assert crash_cause(1) == "exited with status 1 before its result"
