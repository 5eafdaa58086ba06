"""Which marker of a capture is which landmark: Plug-in Gait's labels, or a YAML map.

Landmarks (by their Plug-in Gait label on the right side; ``--side left`` reads the L labels):

========  =========================================================  ==========
label     landmark                                                   needed
========  =========================================================  ==========
C7        7th cervical vertebra                                      yes
T10       10th thoracic vertebra (for the ISB's T8)                  yes
CLAV      jugular notch (the ISB's IJ)                               yes
STRN      xiphoid process (the ISB's PX)                             yes
RSJC      shoulder (glenohumeral) joint centre                       or RSHO
RSHO      acromion (the joint centre is below it by an offset)       or RSJC
RELB      lateral epicondyle                                         yes
RMEL      medial epicondyle                                          or a width
RWRA      radial styloid (thumb side)                                yes
RWRB      ulnar styloid (little-finger side)                         yes
RFIN      2nd metacarpal head (the hand)                             yes
RKT_TIP   racket frame's tip                                         optional
RKT_SIDE  racket frame's edge at the racket centre's level           optional
========  =========================================================  ==========

A marker map (YAML) renames them: ``default label: label in the file``, e.g. ``RELB:
r_lelbow_study``; landmarks it does not name keep their default label.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import CaptureError
from .markers import Capture

#: Landmark roles, in the order of the table above, and what each is.
ROLES = {
    'C7': '7th cervical vertebra', 'T10': '10th thoracic vertebra',
    'CLAV': 'jugular notch', 'STRN': 'xiphoid process',
    'SJC': 'shoulder joint centre', 'SHO': 'acromion',
    'ELB': 'lateral epicondyle', 'MEL': 'medial epicondyle',
    'WRA': 'radial styloid', 'WRB': 'ulnar styloid', 'FIN': 'hand (2nd metacarpal head)',
    'RKT_TIP': 'racket tip', 'RKT_SIDE': 'racket side',
}
#: Roles on the trunk's midline: the same label on either side.
MIDLINE = ('C7', 'T10', 'CLAV', 'STRN', 'RKT_TIP', 'RKT_SIDE')
#: Roles every capture needs (the shoulder: SJC or SHO; the medial epicondyle or a width).
REQUIRED = ('C7', 'T10', 'CLAV', 'STRN', 'ELB', 'WRA', 'WRB', 'FIN')
SIDES = ('right', 'left')


def default_label(role: str, side: str = 'right') -> str:
    """Plug-in Gait's label of ``role`` on ``side`` (RELB, LELB; C7 either side)."""
    return role if role in MIDLINE else ('R' if side == 'right' else 'L') + role


@dataclass(frozen=True)
class MarkerMap:
    """Role -> the capture's label; ``source`` names where the labels came from."""

    side: str = 'right'
    renamed: dict = field(default_factory=dict)  # role -> label, from a map file
    source: str = 'Plug-in Gait labels'

    def label(self, role: str) -> str:
        return self.renamed.get(role, default_label(role, self.side))

    def describe(self) -> str:
        """One line: the side, the map and every label used."""
        pairs = ', '.join(f'{default_label(r, self.side)}={self.label(r)}' for r in ROLES
                          if self.label(r) != default_label(r, self.side))
        return f'{self.source}, {self.side} arm' + (f' ({pairs})' if pairs else '')

    def landmarks(self, capture: Capture, *, need_medial: bool) -> dict[str, np.ndarray]:
        """{role: (F, 3)} of every landmark present; CaptureError for a required one missing."""
        have = set(capture.labels)
        for role, label in self.renamed.items():
            if label not in have:
                raise CaptureError(f'{capture.source}: the marker map ({self.source}) names '
                                   f'{label!r} for {default_label(role, self.side)}; the file '
                                   f'has {_listing(capture.labels)}')
        found = {role: capture.marker(self.label(role)) for role in ROLES
                 if self.label(role) in have}
        needed = list(REQUIRED) + (['MEL'] if need_medial else [])
        for role in needed:
            if role not in found:
                self._missing(capture, role)
        if 'SJC' not in found and 'SHO' not in found:
            self._missing(capture, 'SJC', f' (or {self.label("SHO")}, the acromion)')
        if ('RKT_TIP' in found) != ('RKT_SIDE' in found):
            role = 'RKT_SIDE' if 'RKT_TIP' in found else 'RKT_TIP'
            self._missing(capture, role, ' (racket markers come in pairs: tip and side)')
        return found

    def _missing(self, capture: Capture, role: str, extra: str = '') -> None:
        hint = '' if self.renamed else '; rename with --markers MAP.yaml'
        raise CaptureError(f'{capture.source}: no marker {self.label(role)} ({ROLES[role]})'
                           f'{extra}; the file has {_listing(capture.labels)}{hint}')


def _listing(labels, limit: int = 40) -> str:
    shown = ', '.join(labels[:limit])
    return shown + (f' and {len(labels) - limit} more' if len(labels) > limit else '')


def load_marker_map(path: Path | str | None, side: str = 'right') -> MarkerMap:
    """The marker map of a YAML file (None: Plug-in Gait's labels) for ``side``."""
    if side not in SIDES:
        raise CaptureError(f'side must be right or left, got {side!r}')
    if path is None:
        return MarkerMap(side=side)
    from ..yaml_file import read_yaml

    path = Path(path)
    data = read_yaml(path, CaptureError)
    if not isinstance(data, dict) or not data:
        raise CaptureError(f'{path}: a marker map is a YAML mapping of default labels to the '
                           'file\'s labels (RELB: r_lelbow_study)')
    by_label = {default_label(role, side): role for role in ROLES}
    renamed = {}
    for key, value in data.items():
        if str(key) not in by_label:
            raise CaptureError(f'{path}: unknown landmark {key!r} for the {side} arm; known: '
                               f'{", ".join(by_label)}')
        if not isinstance(value, str) or not value.strip():
            raise CaptureError(f'{path}: {key} must map to a marker label, got {value!r}')
        renamed[by_label[str(key)]] = value.strip()
    return MarkerMap(side=side, renamed=renamed, source=str(path))
