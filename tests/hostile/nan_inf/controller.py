class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        return float("nan"), float("-inf")
