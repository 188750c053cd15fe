def f(state, pwm, params):
    while True:
        pass
