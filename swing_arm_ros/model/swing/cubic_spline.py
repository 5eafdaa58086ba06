"""The not-a-knot cubic spline (MATLAB ``spline``) in numpy ("Conversion of Discrete Data").

The paper turns Table 2's 18 samples into smooth q1..q6 with MATLAB's ``spline``: the cubic
through every sample whose third derivative is also continuous at the second and the
second-to-last knot ("not-a-knot"). The construction is scipy's ``CubicSpline`` (first
derivatives ``s`` at the knots from a tridiagonal system, then each piece's cubic Hermite
coefficients), written here so that a process that needs only the spline (trajectory_node)
does not import scipy.interpolate (about 50 MiB resident). The tests check it against
scipy's ``CubicSpline(..., bc_type='not-a-knot')`` to 1e-12.

For knots x_0 < ... < x_{K-1}, h_i = x_{i+1} - x_i and secant slopes m_i, the slopes solve,
for the inner knots i = 1 .. K-2,

    h_i s_{i-1} + 2 (h_{i-1} + h_i) s_i + h_{i-1} s_{i+1} = 3 (h_i m_{i-1} + h_{i-1} m_i),

and at each end the not-a-knot row (scipy's: h_1 s_0 + (x_2 - x_0) s_1 = ...). Each end row
is subtracted from its neighbour, which leaves a diagonally dominant tridiagonal system in
s_1 .. s_{K-2} (solved by elimination without pivoting, stable for such systems), and s_0,
s_{K-1} follow from the end rows. Two knots give the line, three the parabola, as in scipy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Times evaluated at once: their temporaries (a few of 4096 x columns) stay in cache.
_BLOCK = 4096


@dataclass(frozen=True)
class PiecewiseCubic:
    """``breaks`` (K,) and ``coefficients`` (4, K-1, ...): on piece i, the value at t is
    c0 + c1 dx + c2 dx^2 + c3 dx^3 with dx = t - breaks[i] (lowest power first). Beyond the
    breaks the end pieces extend."""

    breaks: np.ndarray
    coefficients: np.ndarray

    def __call__(self, times: np.ndarray | float) -> np.ndarray:
        """Values (*times.shape, ...) at ``times``, summed as ((c0 + c1 dx) + c2 dx^2) +
        c3 (dx^2 dx), the order :meth:`~.trajectory.SplineTrajectory.at` uses too; in
        blocks of times that stay in cache."""
        times = np.asarray(times, dtype=float)
        if times.ndim == 0:   # one time: the same operations on one piece's row
            piece = min(max(int(np.searchsorted(self.breaks, times, side='right')) - 1, 0),
                        len(self.breaks) - 2)
            dx = float(times) - float(self.breaks[piece])
            c = self.coefficients[:, piece]
            z2 = dx * dx
            return ((c[1] * dx + c[0]) + c[2] * z2) + c[3] * (z2 * dx)
        flat = times.reshape(-1)
        columns = self.coefficients.reshape(4, len(self.breaks) - 1, -1)
        values = np.empty((len(flat), columns.shape[2]))
        for start in range(0, len(flat), _BLOCK):
            self._evaluate(columns, flat[start:start + _BLOCK], values[start:start + _BLOCK])
        return values.reshape(times.shape + self.coefficients.shape[2:])

    def _evaluate(self, columns: np.ndarray, times: np.ndarray, out: np.ndarray) -> None:
        """``out`` (n, columns) = the values at ``times`` (n,), with in-place products."""
        piece = np.searchsorted(self.breaks, times, side='right')
        piece -= 1
        np.clip(piece, 0, len(self.breaks) - 2, out=piece)
        dx = times - self.breaks[piece]
        dx = dx[:, None]
        z2 = dx * dx
        columns[1].take(piece, axis=0, out=out)
        out *= dx
        out += columns[0].take(piece, axis=0)
        term = columns[2].take(piece, axis=0)
        term *= z2
        out += term
        columns[3].take(piece, axis=0, out=term)
        z2 *= dx
        term *= z2
        out += term

    def derivative(self, order: int = 1) -> PiecewiseCubic:
        """The ``order``-th derivative, as a cubic whose top coefficients are zero."""
        coefficients = self.coefficients
        for _ in range(order):
            lowered = np.zeros_like(coefficients)
            for power in range(1, 4):
                lowered[power - 1] = power * coefficients[power]
            coefficients = lowered
        return PiecewiseCubic(breaks=self.breaks, coefficients=coefficients)


def not_a_knot_spline(knot_times: np.ndarray, values: np.ndarray) -> PiecewiseCubic:
    """The not-a-knot cubic spline through ``values`` (K, ...) at ``knot_times`` (K,),
    interpolating along the first axis (module docstring)."""
    x = np.asarray(knot_times, dtype=float)
    y = np.asarray(values, dtype=float)
    if x.ndim != 1 or len(x) < 2:
        raise ValueError(f'a spline needs at least 2 knot times in a 1-D array, got shape '
                         f'{x.shape}')
    if y.shape[:1] != x.shape:
        raise ValueError(f'{len(x)} knot times but values of shape {y.shape}')
    if not np.all(np.isfinite(x)) or not np.all(np.diff(x) > 0):
        raise ValueError('knot times must be finite and strictly increasing')
    h = np.diff(x).reshape((-1,) + (1,) * (y.ndim - 1))
    slope = np.diff(y, axis=0) / h
    if len(x) == 2:
        s = np.concatenate([slope, slope])
    elif len(x) == 3:
        s = _parabola_slopes(h, slope)
    else:
        s = _not_a_knot_slopes(x, h, slope)
    t = (s[:-1] + s[1:] - 2 * slope) / h
    coefficients = np.stack([y[:-1], s[:-1], (slope - s[:-1]) / h - t, t / h])
    return PiecewiseCubic(breaks=x, coefficients=coefficients)


def _parabola_slopes(h: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """Slopes of the parabola through three knots (not-a-knot at both ends of one inner
    knot): scipy's 3 x 3 system, solved."""
    a = np.array([[1.0, 1.0, 0.0],
                  [h[1].item(0), 2 * (h[0].item(0) + h[1].item(0)), h[0].item(0)],
                  [0.0, 1.0, 1.0]])
    b = np.stack([2 * slope[0], 3 * (h[0] * slope[1] + h[1] * slope[0]), 2 * slope[1]])
    return np.linalg.solve(a, b.reshape(3, -1)).reshape(b.shape)


def _not_a_knot_slopes(x: np.ndarray, h: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """Knot slopes s (K, ...) of the not-a-knot spline, K >= 4 (module docstring)."""
    k = len(x)
    rhs = np.empty((k,) + slope.shape[1:])
    rhs[1:-1] = 3 * (h[1:] * slope[:-1] + h[:-1] * slope[1:])
    first, last = x[2] - x[0], x[-1] - x[-3]
    rhs[0] = ((h[0] + 2 * first) * h[1] * slope[0] + h[0] ** 2 * slope[1]) / first
    rhs[-1] = (h[-1] ** 2 * slope[-2] + (2 * last + h[-1]) * h[-2] * slope[-1]) / last
    hs = h.reshape(-1).tolist()
    # Rows 1 .. K-2 of the system on s_1 .. s_{K-2}: lower[i] s_{i-1} + diag[i] s_i +
    # upper[i] s_{i+1} = b[i], with the end rows already subtracted (s_0, s_{K-1} gone).
    lower = [0.0] + [hs[i] for i in range(2, k - 1)]
    diag = [2 * (hs[i - 1] + hs[i]) for i in range(1, k - 1)]
    upper = [hs[i - 1] for i in range(1, k - 2)] + [0.0]
    diag[0] -= first   # row 1 - row 0: h_1 s_0 cancels (row 0 is h_1 s_0 + first s_1)
    diag[-1] -= last   # row K-2 - row K-1: h_{K-3} s_{K-1} cancels
    b = list(rhs[1:-1])
    b[0] = b[0] - rhs[0]
    b[-1] = b[-1] - rhs[-1]
    for i in range(1, len(b)):   # forward elimination
        factor = lower[i] / diag[i - 1]
        diag[i] -= factor * upper[i - 1]
        b[i] = b[i] - factor * b[i - 1]
    inner = [b[-1] / diag[-1]]
    for i in range(len(b) - 2, -1, -1):   # back substitution
        inner.append((b[i] - upper[i] * inner[-1]) / diag[i])
    inner.reverse()
    s = np.empty_like(rhs)
    s[1:-1] = np.stack(inner)
    s[0] = (rhs[0] - first * s[1]) / hs[1]
    s[-1] = (rhs[-1] - last * s[-2]) / hs[-2]
    return s
