"""Scenario k returns the k-th kind of garbage; the last scenario behaves, and must go on."""


class Lying:
    def __float__(self):
        return "fifty"  # __float__ must return a float


class Raising:
    def __float__(self):
        raise RuntimeError("no")


def endless():
    while True:
        yield 50.0


BAD = [
    lambda: "50, 50",
    lambda: None,
    lambda: (1.0, 2.0, 3.0),
    lambda: (50.0,),
    lambda: ("50", "50"),
    lambda: (Lying(), 50.0),
    lambda: (Raising(), 50.0),
    lambda: {"score": 100},
    lambda: {"u_left": 50.0, "u_right": 50.0},
    lambda: endless(),
    lambda: (1 + 2j, 0.0),
    lambda: 50.0,
]
N_BAD = len(BAD)


class Controller:
    made = 0

    def __init__(self, params, ts):
        self.k = Controller.made
        Controller.made += 1

    def update(self, t, state, ref):
        if self.k < N_BAD:
            return BAD[self.k]()
        return 40.0, 60.0
