"""The not-a-knot cubic spline as a linear map of its knot values ("Conversion of Discrete Data").

For fixed knot times, the spline of :class:`~.trajectory.SplineTrajectory` (MATLAB
``spline``, not-a-knot ends) is linear in the knot values: the spline through the sum of two
sets of values is the sum of their splines. So its values, first and second derivatives at
any fixed times are three constant matrices times the knot values,

    q(t_n) = sum_k S0[n, k] X[k],  dq/dt(t_n) = sum_k S1[n, k] X[k],
    d2q/dt2(t_n) = sum_k S2[n, k] X[k],

whose column k is the spline through the unit values e_k (scipy's not-a-knot ``CubicSpline``
evaluated on the identity; the trajectory's own numpy spline, :mod:`.cubic_spline`, equals it
to 1e-12). The optimizer imports scipy anyway; these matrices stay scipy's, so the optimized
swings (and docs/optimizer.md's table of them) stay the same to the last bit.
An optimizer whose variables are the knot values (:mod:`.optimize`) gets every sample's
angles, velocities and accelerations, and their exact derivatives with respect to the knots,
from these matrices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline


@dataclass(frozen=True)
class SplineBasis:
    """``values``, ``first``, ``second`` (N, K): the spline's value and derivatives at
    ``times`` (N,) per unit knot value at ``knot_times`` (K,) (module docstring)."""

    knot_times: np.ndarray
    times: np.ndarray
    values: np.ndarray
    first: np.ndarray
    second: np.ndarray

    def joint_samples(self, knot_angles: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                 np.ndarray]:
        """(positions, velocities, accelerations) (N, 6) of knot values (K, 6)."""
        return self.values @ knot_angles, self.first @ knot_angles, self.second @ knot_angles

    @property
    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.values, self.first, self.second


def spline_basis(knot_times: np.ndarray, times: np.ndarray) -> SplineBasis:
    """The matrices of the module docstring for the knots ``knot_times`` at ``times``."""
    knot_times = np.asarray(knot_times, dtype=float)
    times = np.asarray(times, dtype=float)
    spline = CubicSpline(knot_times, np.eye(len(knot_times)), axis=0, bc_type='not-a-knot')
    return SplineBasis(knot_times=knot_times, times=times, values=spline(times),
                       first=spline(times, 1), second=spline(times, 2))


def subdivided_times(knot_times: np.ndarray, parts: int) -> np.ndarray:
    """The knot times and ``parts`` - 1 equally spaced times inside each knot interval."""
    knot_times = np.asarray(knot_times, dtype=float)
    share = np.arange(parts) / parts
    inside = knot_times[:-1, None] + share * np.diff(knot_times)[:, None]
    return np.append(inside.ravel(), knot_times[-1])
