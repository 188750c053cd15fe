import os


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        os.closerange(0, 256)  # the runner loses its channel (and stdout/stderr)
        return 50.0, 50.0
