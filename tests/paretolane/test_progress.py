"""A campaign's progress (paretolane.experiments.common.Progress): a tqdm bar on a terminal, one
plain line per finished task in a log."""

import fcntl
import os
import pty
import struct
import subprocess
import sys
import termios

SCRIPT = (
    "from paretolane.experiments.common import Progress\np = Progress(3)\n"
    "for k in range(3):\n    p.step(f'cell {k}: OK')\n"
)


def _read_all(leader: int) -> str:
    """What was written to a pty whose other end has closed."""
    output = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the other end closed: all read
            break
        if not chunk:
            break
        output += chunk
    os.close(leader)
    return output.decode(errors="replace")


def test_in_a_log_each_finished_task_is_one_line(capsys):
    from paretolane.experiments.common import Progress

    progress = Progress(2)
    progress.step("a: OK")
    progress.step("b: INFEASIBLE")
    lines = capsys.readouterr().out.splitlines()
    assert [line.split(" (")[0] for line in lines] == ["  [1/2] a: OK", "  [2/2] b: INFEASIBLE"]
    assert lines[-1].endswith("ETA 0 s)")


def test_on_a_terminal_it_is_one_tqdm_bar_that_ends_full():
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a 100 x 24 terminal
    done = subprocess.run([sys.executable, "-c", SCRIPT], stdout=follower, stderr=follower, timeout=120)
    os.close(follower)
    text = _read_all(leader)
    assert done.returncode == 0, text
    assert "100%" in text and "3/3" in text and "cell 2: OK" in text and "[1/3]" not in text


def test_a_terminal_without_a_size_gets_the_plain_lines():
    leader, follower = pty.openpty()  # 0 x 0, as under `script` or some CI runners
    done = subprocess.run([sys.executable, "-c", SCRIPT], stdout=follower, stderr=follower, timeout=120)
    os.close(follower)
    text = _read_all(leader)
    assert done.returncode == 0 and "[3/3] cell 2: OK" in text, text
