"""3-vectors as tuples of components, for the chain (:mod:`.kinematics`) and the inverse
dynamics (:mod:`.dynamics`).

Each component is either an (N,) array (a batch) or a Python float (N = 1, or a constant such
as the world axes). The same arithmetic serves both, so a single posture costs Python float
operations instead of numpy calls on one-element arrays, and a batch costs one numpy call
per component.
"""

from __future__ import annotations


def cross(a: tuple, b: tuple) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def add(a: tuple, b: tuple) -> tuple:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scaled(k, a: tuple) -> tuple:
    return (k * a[0], k * a[1], k * a[2])


def combination(j, a: tuple, k, b: tuple) -> tuple:
    """j a + k b."""
    return (j * a[0] + k * b[0], j * a[1] + k * b[1], j * a[2] + k * b[2])


def negated(a: tuple) -> tuple:
    return (-a[0], -a[1], -a[2])


def sub(a: tuple, b: tuple) -> tuple:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot(a: tuple, b: tuple):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def in_world(local: tuple, axes: tuple) -> tuple:
    """A vector given in a frame (components along its axes) in world components; terms with
    a zero constant component are skipped."""
    out = None
    for k, axis in zip(local, axes):
        if isinstance(k, float) and k == 0.0:
            continue
        term = (k * axis[0], k * axis[1], k * axis[2])
        out = term if out is None else add(out, term)
    return out if out is not None else (0.0, 0.0, 0.0)


def in_frame(world: tuple, axes: tuple) -> tuple:
    """A world vector's components along a frame's axes."""
    return (dot(world, axes[0]), dot(world, axes[1]), dot(world, axes[2]))


def times_matrix(matrix: tuple, vector: tuple) -> tuple:
    """A constant 3x3 matrix (rows of floats) times a vector; zero entries are skipped."""
    out = []
    for row in matrix:
        total = 0.0
        for coefficient, component in zip(row, vector):
            if coefficient != 0.0:
                total = total + coefficient * component
        out.append(total)
    return tuple(out)
