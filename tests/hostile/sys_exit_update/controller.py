import sys


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        sys.exit(3)
