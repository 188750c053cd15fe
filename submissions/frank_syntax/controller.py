# Frank: a missing colon.
class Controller
    def __init__(self, params, ts):
        self.params = params

    def update(self, t, state, ref):
        return 50.0, 50.0
