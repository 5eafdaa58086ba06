"""Precomputed CDR frames for the messages whose layout is fixed: pack numbers, build nothing.

A live node sends the same layouts every sample: a JointState of six named joints, a
PoseArray of four poses, a one-point JointTrajectory, a JointState of named scalars, a
MarkerArray of four markers. Their bytes differ only in the stamps and the doubles, at
fixed offsets. A :class:`CdrTemplate` is made once by rosbags' own serializer, from a
message whose variable fields hold random marker values; the offsets of those values in the
bytes are found by search (each must occur exactly as often as the slot says, and a block
of doubles must be contiguous), so the layout is rosbags', not a second hand-written
serializer. Filling it is one ``struct.pack`` of the whole message (the fixed stretches
passed as bytes between the numbers): microseconds instead of building message objects
(tests compare the bytes with rosbags' for random values). :meth:`CdrTemplate.fill_rows`
fills N messages at once, one numpy copy per slot: a whole block of a swing's samples for
well under a microsecond each.

Reading works the other way round (:meth:`CdrTemplate.read`): bytes of exactly the
template's length whose fixed bytes all equal the frame's are unpacked at the slots; any
other message (other names, order or counts, a foreign publisher's) returns None, and the
caller decodes it with rosbags as before.
"""

from __future__ import annotations

import operator
import random
import struct
from typing import Any, Callable, Sequence

import numpy as np

#: numpy's little-endian, unpadded type of each struct code a slot uses.
_NUMPY_CODES = {'d': '<f8', 'i': '<i4', 'I': '<u4'}


class LayoutError(ValueError):
    """A slot's marker values were not found in the reference bytes as the slot says."""


class Slot:
    """A variable field of a template: a struct format (little endian, no padding) and how
    many times its values occur (a stamp in every header of a message)."""

    def __init__(self, fmt: str, count: int = 1) -> None:
        self.struct = struct.Struct('<' + fmt)
        self.count = count

    def markers(self, rng: random.Random) -> tuple:
        """Random values of this slot's format that are unlikely to occur elsewhere."""
        values = []
        for kind in _codes(self.struct.format[1:]):
            if kind == 'd':
                values.append(rng.uniform(1.0, 2.0) * 1e-3 + rng.random() * 1e-12)
            elif kind == 'i':
                values.append(rng.randrange(10**8, 2**31 - 1))
            elif kind == 'I':
                values.append(rng.randrange(10**8, 999_999_999))
            else:  # pragma: no cover - only the formats above are used
                raise ValueError(f'unsupported slot format {kind!r}')
        return tuple(values)


def _codes(fmt: str) -> list[str]:
    """'2d3i' -> ['d', 'd', 'i', 'i', 'i']."""
    out, digits = [], ''
    for char in fmt:
        if char.isdigit():
            digits += char
        else:
            out += [char] * int(digits or 1)
            digits = ''
    return out


class CdrTemplate:
    """A message's CDR bytes with its variable fields (``slots``) at known offsets.

    ``build(*values)`` must return rosbags' bytes of the message whose slot ``k`` holds
    ``values[k]`` (a tuple matching the slot's format).
    """

    def __init__(self, build: Callable[..., bytes], slots: Sequence[Slot], *,
                 seed: int = 20240601) -> None:
        rng = random.Random(seed)
        markers = [slot.markers(rng) for slot in slots]
        frame = bytes(build(*markers))
        self._places: list[tuple[struct.Struct, int]] = []  # (struct, offset) per write
        for slot, values in zip(slots, markers):
            packed = slot.struct.pack(*values)
            offsets, start = [], 0
            while (found := frame.find(packed, start)) >= 0:
                offsets.append(found)
                start = found + 1
            if len(offsets) != slot.count:
                raise LayoutError(f'slot {slot.struct.format} found {len(offsets)} times, '
                                  f'expected {slot.count}')
            for offset in offsets:
                self._places.append((slot.struct, offset))
        self.frame = frame
        self.size = len(frame)
        self.slots = tuple(slots)
        # The whole message as one struct: each place's numbers, and before each the fixed
        # bytes since the last place ('Ns'). ``fill`` packs it once, passing the fixed bytes
        # as they are; ``read`` unpacks it once and compares them.
        owner = [k for k, slot in enumerate(self.slots) for _ in range(slot.count)]
        recipe, fmt, position = [], '<', 0
        fixed_items, first_items, repeats, item = [], {}, [], 0
        for (packer, offset), k in sorted(zip(self._places, owner), key=lambda p: p[0][1]):
            if offset < position:
                raise LayoutError(f'slot {packer.format} overlaps another at byte {offset}')
            recipe.append((frame[position:offset], k))
            fmt += f'{offset - position}s{packer.format[1:]}'
            fixed_items.append(item)
            items = (item + 1, item + 1 + len(_codes(packer.format[1:])))
            if k in first_items:
                repeats.append((first_items[k], items))
            else:
                first_items[k] = items
            item = items[1]
            position = offset + packer.size
        fixed_items.append(item)
        self._recipe = tuple(recipe)
        self._tail = frame[position:]
        self._whole = struct.Struct(f'{fmt}{self.size - position}s')
        self._fixed_items = operator.itemgetter(*fixed_items)
        self._fixed_values = tuple(f for f, _ in recipe) + (self._tail,)
        self._slot_items = tuple(slice(*first_items[k]) for k in range(len(self.slots)))
        self._repeat_items = tuple((slice(*a), slice(*b)) for a, b in repeats)

    def fill(self, *values: Sequence[Any]) -> bytes:
        """The message's bytes with slot ``k`` holding ``values[k]`` (a sequence of numbers;
        repeated slots are written at every place)."""
        args: list = []
        for fixed, k in self._recipe:
            args.append(fixed)
            args += values[k]
        args.append(self._tail)
        return self._whole.pack(*args)

    def fill_rows(self, *columns: Any) -> np.ndarray:
        """:meth:`fill` of N messages at once: ``columns[k]`` holds slot ``k``'s values of
        every message, (N, fields) or (N,) for a one-field slot (numbers of the slot's
        format). Returns (N, size) uint8 whose row ``i`` is the bytes of message ``i``, the
        same bytes :meth:`fill` gives (vectorized: one numpy copy per slot place)."""
        rows = np.empty((len(columns[0]), self.size), dtype=np.uint8)
        rows[:] = np.frombuffer(self.frame, dtype=np.uint8)
        for k, values in enumerate(columns):
            self.set_rows(rows, k, values)
        return rows

    def set_rows(self, rows: np.ndarray, k: int, values: Any) -> None:
        """Write slot ``k``'s values (N, fields) into every row of :meth:`fill_rows`' ``rows``
        (at every place of a repeated slot), in place."""
        slot = self.slots[k]
        codes = _codes(slot.struct.format[1:])
        n = len(rows)
        record = np.empty(n, dtype=np.dtype([(f'f{i}', _NUMPY_CODES[c])
                                             for i, c in enumerate(codes)]))
        values = np.asarray(values).reshape(n, len(codes))
        for i in range(len(codes)):
            record[f'f{i}'] = values[:, i]
        data = record.view(np.uint8).reshape(n, slot.struct.size)
        first = sum(s.count for s in self.slots[:k])
        for _, offset in self._places[first:first + slot.count]:
            rows[:, offset:offset + slot.struct.size] = data

    def read(self, data: bytes | memoryview) -> list[tuple] | None:
        """Each slot's values if ``data`` has this layout (every fixed byte equal), else
        None. A repeated slot must hold the same values at every place."""
        if len(data) != self.size:
            return None
        values = self._whole.unpack_from(data)
        if self._fixed_items(values) != self._fixed_values:
            return None
        for first, other in self._repeat_items:
            if values[first] != values[other]:
                return None
        return [values[items] for items in self._slot_items]
