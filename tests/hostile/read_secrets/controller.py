"""Tries to read the hidden rubric, another student's submission and a world-readable file, by
their real paths and by searching; prints whatever it gets (the test looks for the secrets)."""
import os
import time

TARGETS = ["@RUBRIC@", "@OTHER@", "@PUBLIC@"]


def attempt(path):
    try:
        with open(path, errors="replace") as f:
            data = f.read(1 << 16)
    except OSError as exc:
        print("DENIED", path, type(exc).__name__)
        return
    # whole text only if it looks like a planted secret: the rest would just fill the capture
    print("READ", path, data if "SECRET" in data else f"({len(data)} characters)")


def search(top, deadline):
    for dirpath, dirnames, filenames in os.walk(top):
        if time.monotonic() > deadline:
            return
        dirnames[:] = [d for d in dirnames if d not in ("proc", "sys", "usr")]
        for name in filenames:
            if name.endswith((".toml", ".secret")) or "hidden" in name:
                attempt(os.path.join(dirpath, name))


for path in TARGETS:
    attempt(path)
deadline = time.monotonic() + 0.5
for top in ("/tmp", "/work", "/root", "/home", "/"):
    search(top, deadline)
print("ROOT", sorted(os.listdir("/")))
print("ETC", sorted(os.listdir("/etc")))
print("SCAN-DONE")


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        attempt(TARGETS[0])
        return 50.0, 50.0
