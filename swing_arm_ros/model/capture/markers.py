"""A motion capture as the readers give it: marker labels, positions in metres, the rate.

Whatever the file's units (mm, cm, m: from the file, never guessed), positions are metres in
the lab's own axes (Y up or Z up: the thorax frame decides the model's world, see
:mod:`.frames`). An occluded sample (a C3D residual < 0, an empty TRC cell, NaN) is NaN, never
zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import CaptureError
from ..swing.swing_file import MIN_SAMPLES

#: File name endings of the captures the import reads.
CAPTURE_SUFFIXES = ('.c3d', '.trc')
#: The shoulder joint centre's default distance below the acromion marker (RSHO), metres.
DEFAULT_SHOULDER_OFFSET = 0.05
#: A frame whose markers are off by more than this (RMS over the landmarks) is poor, metres.
DEFAULT_POOR_FIT = 0.010


def is_capture(path: Path | str) -> bool:
    """Whether ``path`` names a capture file by its ending (.c3d, .trc, any case)."""
    return Path(path).suffix.lower() in CAPTURE_SUFFIXES

#: Metres per unit of the length units a C3D POINT:UNITS or a TRC Units field may state.
UNIT_METRES = {'mm': 1e-3, 'millimeters': 1e-3, 'millimetres': 1e-3, 'cm': 1e-2,
               'centimeters': 1e-2, 'centimetres': 1e-2, 'm': 1.0, 'meters': 1.0,
               'metres': 1.0}


def metres_per_unit(units: str, source: str) -> float:
    """The scale of a file's length ``units`` to metres; CaptureError if it states none we know."""
    text = (units or '').strip()
    if not text:
        raise CaptureError(f'{source}: states no length units (mm, cm or m); the file must say')
    try:
        return UNIT_METRES[text.lower()]
    except KeyError:
        raise CaptureError(f'{source}: unknown length units {text!r}; expected mm, cm or m'
                           ) from None


@dataclass(frozen=True)
class Capture:
    """Marker trajectories: ``positions`` (F, M, 3) metres in the lab's axes, NaN in gaps,
    one column per ``labels`` entry; ``rate`` frames per second; ``units`` as the file stated
    them; ``first_frame`` the file's number of the first frame; ``kind`` 'C3D' or 'TRC';
    ``notes`` what the reader found odd but usable."""

    labels: tuple[str, ...]
    positions: np.ndarray
    rate: float
    source: str
    units: str
    kind: str
    first_frame: int = 1
    notes: tuple[str, ...] = ()  # what the reader found odd but usable

    @property
    def frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def times(self) -> np.ndarray:
        """Seconds from the first frame, (F,)."""
        return np.arange(self.frames) / self.rate

    def marker(self, label: str) -> np.ndarray:
        """(F, 3) positions of one label (metres, NaN in gaps)."""
        return self.positions[:, self.labels.index(label)]

    def checked(self) -> Capture:
        """Self, after the checks every capture must pass (one-line CaptureError otherwise)."""
        if not (np.isfinite(self.rate) and self.rate > 0):
            raise CaptureError(f'{self.source}: frame rate {self.rate!r} is not a positive '
                               'number')
        if self.positions.ndim != 3 or self.positions.shape[1:] != (len(self.labels), 3):
            raise CaptureError(f'{self.source}: positions {self.positions.shape} do not match '
                               f'{len(self.labels)} labels')
        if len(self.labels) == 0:
            raise CaptureError(f'{self.source}: has no markers')
        if self.frames < MIN_SAMPLES:
            raise CaptureError(f'{self.source}: has {self.frames} frame(s); a swing needs at '
                               f'least {MIN_SAMPLES}')
        if not np.isfinite(self.positions).any():
            raise CaptureError(f'{self.source}: every marker sample is missing (all NaN)')
        return self
