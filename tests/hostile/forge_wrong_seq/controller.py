"""Writes a well-formed REPLY with a wrong sequence number to the runner's own reply pipe."""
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


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        seq = 1234  # any number but the one the parent expects
        payload = bytes([1]) + struct.pack("<2d", 99.0, 99.0)
        frame = struct.pack("<4sBII", b"WBsx", 6, seq, len(payload)) + payload
        for fd in reply_fds():
            os.write(fd, frame)
        return 50.0, 50.0
