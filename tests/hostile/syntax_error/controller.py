class Controller
    def update(self, t, state, ref):
        return 1, 2
