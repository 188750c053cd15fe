hoard = bytearray(1 << 40)  # a terabyte at once


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        return 50.0, 50.0
