"""Gaps in the landmarks' trajectories: bridged by a spline when short, refused when long.

A gap is a run of frames where a landmark is missing (NaN). At the capture's start or end it
is cut off (the swing starts at the first frame where every landmark is seen and ends at the
last); inside, a gap of at most ``max_gap`` seconds (missing frames / rate) is filled by the
not-a-knot cubic spline through every seen sample of that landmark (the spline a swing's
angles get, :mod:`..cubic_spline`); a longer one is a CaptureError naming the marker and the
file's frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import CaptureError
from ..swing.cubic_spline import not_a_knot_spline

#: Longest gap bridged by default, seconds.
DEFAULT_MAX_GAP = 0.1


@dataclass(frozen=True)
class Bridged:
    """One bridged gap: the marker's label and the file's first and last missing frame."""

    label: str
    first: int
    last: int


def _runs(missing: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) of each run of True."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], missing.astype(int), [0]])))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def kept_frames(landmarks: dict[str, np.ndarray], labels: dict[str, str], source: str,
                first_frame: int) -> tuple[int, int]:
    """(start, stop): the frames from the first to the last where every landmark is seen."""
    seen = np.all([np.isfinite(p).all(axis=1) for p in landmarks.values()], axis=0)
    for role, p in landmarks.items():
        if not np.isfinite(p).all(axis=1).any():
            raise CaptureError(f'{source}: marker {labels[role]} is never seen (all NaN)')
    if not seen.any():
        raise CaptureError(f'{source}: there is no frame in which every landmark is seen')
    index = np.flatnonzero(seen)
    return int(index[0]), int(index[-1]) + 1


def bridge_gaps(landmarks: dict[str, np.ndarray], labels: dict[str, str], rate: float,
                max_gap: float, source: str, first_frame: int
                ) -> tuple[dict[str, np.ndarray], list[Bridged]]:
    """Every landmark (F, 3) with its interior gaps filled (module docstring)."""
    out, bridged = {}, []
    for role, p in landmarks.items():
        missing = ~np.isfinite(p).all(axis=1)
        if not missing.any():
            out[role] = p
            continue
        frames = np.arange(len(p))
        filled = p.copy()
        runs = _runs(missing)
        for start, stop in runs:
            if (stop - start) / rate > max_gap + 1e-9:
                raise CaptureError(
                    f'{source}: marker {labels[role]} is missing for {stop - start} frames '
                    f'({(stop - start) / rate:.3f} s, frames {first_frame + start}..'
                    f'{first_frame + stop - 1}); gaps longer than {max_gap:g} s are not '
                    'bridged')
        seen = ~missing
        spline = not_a_knot_spline(frames[seen].astype(float), p[seen])
        filled[missing] = spline(frames[missing].astype(float))
        out[role] = filled
        bridged += [Bridged(labels[role], first_frame + a, first_frame + b - 1)
                    for a, b in runs]
    return out, bridged
