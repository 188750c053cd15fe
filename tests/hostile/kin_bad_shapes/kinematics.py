import numpy as np

# phi picks the mistake (the test sends one row per mistake)


def rotate(points, phi, theta, psi):
    points = np.asarray(points)
    return [points, points.T, points.ravel(), points[:, :-1]][int(phi)]


def key_points(phi, theta, psi, params):
    good = {"head": np.zeros(3), "left_rotor": np.zeros(3), "right_rotor": np.zeros(3),
            "counterweight": np.zeros(3)}
    if int(phi) == 0:
        return good
    if int(phi) == 1:
        del good["counterweight"]
        return good
    if int(phi) == 2:
        good["head"] = np.zeros(4)
        return good
    if int(phi) == 3:
        return [np.zeros(3)] * 4
    return np.zeros((4, 3))
