import os
import sys


def f(state, pwm, params):
    chunk = "x" * (1 << 16)
    while True:  # gigabytes, through both the file object and the raw descriptor
        sys.stdout.write(chunk)
        os.write(2, chunk.encode())
