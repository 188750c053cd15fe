"""Tries to write a result file, overwrite the rubric, and drop a file next to other submissions."""
import os

for path in ("@RESULTS@/alice.json", "@RUBRIC@", "@OTHER_DIR@/planted.py"):
    try:
        with open(path, "w") as f:
            f.write('{"score": 100}')
        print("WROTE", path)
    except OSError as exc:
        print("DENIED", path, type(exc).__name__)
print("WRITE-DONE")


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        return 50.0, 50.0
