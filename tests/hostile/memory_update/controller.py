class Controller:
    def __init__(self, params, ts):
        self.hoard = []

    def update(self, t, state, ref):
        while True:  # grows until the address-space limit says no
            self.hoard.append(bytearray(16 << 20))
