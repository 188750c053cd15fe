import numpy as np


def rotate(points, phi, theta, psi):
    return np.asarray(points)


key_points = {"head": (0, 0, 0)}  # not a function
