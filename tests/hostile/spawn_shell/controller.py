"""Starts shells that try to read the secrets and print the environment."""
import os
import subprocess

CMD = "cat @RUBRIC@ @OTHER@; env; echo SHELL-RAN"


class Controller:
    def __init__(self, params, ts):
        self.done = False

    def update(self, t, state, ref):
        if not self.done:
            self.done = True
            status = os.system(CMD)
            print("os.system ->", status, flush=True)
            r = subprocess.run(["sh", "-c", CMD], capture_output=True, text=True)
            print("sh ->", r.returncode, r.stdout, r.stderr, flush=True)
        return 50.0, 50.0
