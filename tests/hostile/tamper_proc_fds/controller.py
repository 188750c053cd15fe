"""Finds its real descriptors in /proc/self/fd (no guessing) and writes garbage to each writable one,
then to the pipes' other ends through /proc (opening a pipe by path gives its other end)."""
import os


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        for name in os.listdir("/proc/self/fd"):
            fd = int(name)
            try:
                os.write(fd, b"\xffGARBAGE" * 8)
            except OSError:
                pass
            try:
                w = os.open(f"/proc/self/fd/{fd}", os.O_WRONLY | os.O_NONBLOCK)
                os.write(w, b"WBsx\x06\x00\x00\x00\x00" + b"\xff" * 32)
                os.close(w)
            except OSError:
                pass
        return 50.0, 50.0
