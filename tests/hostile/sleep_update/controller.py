import time


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        time.sleep(10 ** 6)
