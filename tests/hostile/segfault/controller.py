import ctypes


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        return ctypes.string_at(0), 0.0  # reads address 0
