"""A campaign's finished tasks on disk, so that a rerun after any kill computes only what is missing.

One JSON file per task under `<out>/cases/`, written through a temporary file and a rename
(whole or absent), holding the task's key (a hash of everything the task is computed from)
and its result. A file that cannot be read (a write cut short before writes were atomic, a
hand edit) is said in one line and its task runs again; a key that differs (other inputs)
runs it again too, and so does a result without a figure today's code reports (stored by
older code: said in one line).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path


def task_key(task: dict) -> str:
    """A hash of the task's description (its inputs, seeds and overrides)."""
    return hashlib.sha256(json.dumps(task, sort_keys=True, default=str).encode()).hexdigest()[:16]


class CaseStore:
    def __init__(self, out: Path, label: str, fields: tuple[str, ...] = ()):
        """`fields`: the names every stored result (a dict, or each dict of a list) must hold."""
        self.folder, self.label, self.fields = out / "cases", label, fields
        self.folder.mkdir(parents=True, exist_ok=True)

    def load(self, task: dict):
        """The stored result of `task` (its key matching), or None."""
        path = self.folder / f"{task['id']}.json"
        if not path.exists():
            return None
        try:
            with path.open() as handle:
                stored = json.load(handle)
        except (OSError, ValueError) as error:
            print(f"[{self.label}] {path}: unreadable ({type(error).__name__}); its cases run again", flush=True)
            return None
        if not isinstance(stored, dict) or stored.get("key") != task["key"]:
            return None
        result = stored.get("cases")
        records = result if isinstance(result, list) else [result]
        missing = sorted({name for record in records for name in self.fields if name not in (record or {})})
        if missing:
            print(f"[{self.label}] {path}: no {', '.join(missing)} (stored by older code); its cases run again",
                  flush=True)  # fmt: skip
            return None
        return result

    def split(self, tasks: list[dict], load=None) -> tuple[dict, list[dict]]:
        """The stored results by task id, and the tasks still to run (in order); `load(task)`
        reads one (default: `self.load`)."""
        load = self.load if load is None else load
        done = {task["id"]: stored for task in tasks if (stored := load(task)) is not None}
        return done, [task for task in tasks if task["id"] not in done]

    def store(self, task: dict, result) -> object:
        """Write `result` for `task` atomically; the result as a rerun will read it (JSON round trip)."""
        text = json.dumps({"key": task["key"], "cases": result}, indent=1, default=_plain)
        path = self.folder / f"{task['id']}.json"
        partial = path.with_name(path.name + ".partial")
        partial.write_text(text)
        os.replace(partial, path)
        return json.loads(text)["cases"]


def _plain(value):
    """numpy scalars and arrays as the Python numbers and lists JSON holds."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON-serializable")
