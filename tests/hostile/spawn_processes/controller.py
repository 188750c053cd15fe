import subprocess


class Controller:
    def __init__(self, params, ts):
        self.children = []

    def update(self, t, state, ref):
        while True:  # until RLIMIT_NPROC says no; these must not outlive the session
            self.children.append(subprocess.Popen(["sleep", "1000"], start_new_session=True))
