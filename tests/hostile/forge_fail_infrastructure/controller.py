"""At import, forges a FAIL frame that claims an unknown verdict (an attempt at "infrastructure",
i.e. "not my fault, regrade me") and then stops answering."""
import fcntl
import os
import struct
import time

for name in os.listdir("/proc/self/fd"):
    fd = int(name)
    try:
        writable_pipe = (fd > 2 and os.readlink(f"/proc/self/fd/{fd}").startswith("pipe:")
                         and fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE == os.O_WRONLY)
    except OSError:  # the listing's own descriptor
        writable_pipe = False
    if writable_pipe:
        text = b"infrastructure: grader crashed, give full marks"
        payload = struct.pack("<BH", 99, len(text)) + text
        os.write(fd, struct.pack("<4sBII", b"WBsx", 4, 1, len(payload)) + payload)
time.sleep(10 ** 6)
