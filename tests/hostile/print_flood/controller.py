import os
import sys


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        chunk = "x" * (1 << 16)
        while True:  # gigabytes, through both the file object and the raw descriptors
            sys.stdout.write(chunk)
            os.write(2, chunk.encode())
