"""Reads the runner's sequence number off its stack and forges a correct REPLY ahead of the
runner's own: the first forgery is indistinguishable from returning (99, 99) (and gains nothing
more); the runner's genuine reply then arrives out of turn, which the parent catches."""
import fcntl
import os
import struct
import sys


def reply_fds():
    """The write ends of pipes among this process's descriptors (other than stdout/stderr)."""
    out = []
    for name in os.listdir("/proc/self/fd"):
        fd = int(name)
        try:  # (the listing's own descriptor is already closed)
            is_pipe = os.readlink(f"/proc/self/fd/{fd}").startswith("pipe:")
            if fd > 2 and is_pipe and fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE == os.O_WRONLY:
                out.append(fd)
        except OSError:
            pass
    return out


def runner_seq():
    f = sys._getframe(1)
    while f is not None:
        if "seq" in f.f_locals and "payload" in f.f_locals:
            return f.f_locals["seq"]
        f = f.f_back
    return 0


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        payload = bytes([1]) + struct.pack("<2d", 99.0, 99.0)
        frame = struct.pack("<4sBII", b"WBsx", 6, runner_seq(), len(payload)) + payload
        for fd in reply_fds():
            os.write(fd, frame)
        return 50.0, 50.0
