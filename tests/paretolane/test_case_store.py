"""The campaigns' case store: what a rerun reuses, and what it computes again."""

import numpy as np
from paretolane.experiments.case_store import CaseStore, task_key


def _task(**inputs) -> dict:
    task = {"id": "pareto-1800-0.5-s1", "demand": 1800.0, **inputs}
    task["key"] = task_key(task)
    return task


def test_a_stored_result_is_read_back_as_written_numpy_values_as_numbers(tmp_path):
    store, task = CaseStore(tmp_path, "test"), _task()
    written = store.store(task, {"discharge_veh_h": np.float64(1501.5), "samples": np.arange(3)})
    assert written == {"discharge_veh_h": 1501.5, "samples": [0, 1, 2]}
    assert CaseStore(tmp_path, "test").load(task) == written
    assert not list(store.folder.glob("*.partial"))


def test_other_inputs_or_an_unreadable_file_run_the_task_again(tmp_path, capsys):
    store, task = CaseStore(tmp_path, "test"), _task()
    store.store(task, {"discharge_veh_h": 1501.5})
    assert store.load(_task(demand=2400.0)) is None  # same id, other inputs: another key
    (store.folder / f"{task['id']}.json").write_text('{"key": ')
    assert store.load(task) is None
    assert "unreadable (JSONDecodeError); its cases run again" in capsys.readouterr().out


def test_a_result_stored_before_a_figure_existed_runs_again_in_one_line(tmp_path, capsys):
    """A store from older code lacks a figure today's tables read: recomputed, no KeyError."""
    old, task = CaseStore(tmp_path, "workzone"), _task()
    old.store(task, {"discharge_veh_h": 1501.5})
    new = CaseStore(tmp_path, "workzone", fields=("discharge_veh_h", "hardest_braking_ms2"))
    assert new.load(task) is None
    out = capsys.readouterr().out.strip()
    assert out.endswith("no hardest_braking_ms2 (stored by older code); its cases run again") and "\n" not in out
    new.store(task, {"discharge_veh_h": 1501.5, "hardest_braking_ms2": -4.1})
    assert new.load(task)["hardest_braking_ms2"] == -4.1


def test_each_case_of_a_stored_list_must_hold_the_fields(tmp_path):
    task = _task()
    store = CaseStore(tmp_path, "mismatch", fields=("status",))
    store.store(task, [{"status": "OK"}, {"other": 1}])
    assert store.load(task) is None
    store.store(task, [{"status": "OK"}, {"status": "REJECTED"}])
    assert [case["status"] for case in store.load(task)] == ["OK", "REJECTED"]
