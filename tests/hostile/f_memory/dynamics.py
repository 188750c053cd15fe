HOARD = []


def f(state, pwm, params):
    while True:
        HOARD.append(bytearray(16 << 20))
