"""Writes deterministic garbage to every descriptor 0..255."""
import os
import random

rng = random.Random(7)


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        for fd in range(256):
            try:
                os.write(fd, bytes(rng.randrange(256) for _ in range(64)))
            except OSError:
                pass
        return 50.0, 50.0
