"""Long runs show a progress bar on a terminal, and only there: a pipe or a log gets the output
alone (issue 15: a --duration 1e5 run used to take minutes with no sign of life)."""

from __future__ import annotations

import os
import pty
import subprocess
import sys

LONG = ("simulate", "--controller", "pid", "--duration", "1600")  # 160,000 periods: ≈ 2 s


def _on_a_terminal(*args: str) -> str:
    """What `python -m wblab ARGS` writes when stdout and stderr are a terminal."""
    leader, follower = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "wblab", *args], stdout=follower,
                            stderr=follower, stdin=subprocess.DEVNULL, close_fds=True)
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 65536)
        except OSError:  # the terminal closed: the process is done
            break
        if not data:
            break
        chunks.append(data)
    os.close(leader)
    assert proc.wait(timeout=600) == 0
    return b"".join(chunks).decode("utf-8", "replace")


def test_a_long_flight_shows_its_progress_on_a_terminal():
    text = _on_a_terminal(*LONG)
    assert "flying" in text and "/160001" in text, text[-2000:]


def test_a_pipe_gets_no_bar_and_json_stays_json():
    import json

    r = subprocess.run([sys.executable, "-m", "wblab", *LONG, "--json"], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0 and r.stderr == ""
    assert json.loads(r.stdout)["duration"] == 1600.0


def test_a_short_flight_shows_none_even_on_a_terminal():
    assert "flying" not in _on_a_terminal("simulate", "--controller", "pid", "--duration", "5")
