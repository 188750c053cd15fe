class Controller:
    def __init__(self, params, ts):
        self.k = 0

    def update(self, t, state, ref):
        return 1.0 / (t - t), 50.0
