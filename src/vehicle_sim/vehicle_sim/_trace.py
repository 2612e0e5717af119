import atexit
import os
import time

_events = []
_path = os.environ.get("PL_TRACE")


def mark(tag):
    if _path:
        _events.append((tag, time.monotonic_ns()))


def _dump():
    if _path:
        with open(f"{_path}.{os.getpid()}", "w") as f:
            for tag, t in _events:
                f.write(f"{tag} {t}\n")


atexit.register(_dump)
