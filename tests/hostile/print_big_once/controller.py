import sys

sys.stdout.write("y" * (200 << 20))  # 200 MiB at import, then a normal controller
sys.stdout.flush()


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        print("tick", t)
        return 45.0, 55.0
