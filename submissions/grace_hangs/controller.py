# Grace: waits for the pitch to "converge" inside update — which never happens within one call.
class Controller:
    def __init__(self, params, ts):
        self.params = params

    def update(self, t, state, ref):
        theta = state[1]
        while abs(ref[0] - theta) > 1e-3:
            pass
        return 47.8, 47.8
