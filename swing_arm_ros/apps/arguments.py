"""Argument types the ``swing-arm`` subcommands share: each rejects bad text in one line."""

from __future__ import annotations

import argparse
import math


def _parsed(text: str, kind: type = float) -> float:
    """``text`` as a float (or ``kind``), or one line saying it is not one."""
    try:
        return kind(text)
    except ValueError:
        noun = 'a whole number' if kind is int else 'a number'
        raise argparse.ArgumentTypeError(f'{text!r} is not {noun}') from None


def _checked(value, ok: bool, wanted: str, text: str):
    if not ok:
        raise argparse.ArgumentTypeError(f'must be {wanted}, got {text}')
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _parsed(text)
    return _checked(value, value > 0 and value != float('inf'), 'a positive number', text)


def seconds(text: str) -> float:
    """A finite number of seconds >= 0."""
    value = _parsed(text)
    return _checked(value, math.isfinite(value) and value >= 0, 'a number of seconds >= 0',
                    text)


def finite_seconds(text: str) -> float:
    """A finite number of seconds (any sign)."""
    value = _parsed(text)
    return _checked(value, math.isfinite(value), 'a finite number of seconds', text)


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    value = _parsed(text, int)
    return _checked(value, value >= 1, 'at least 1', text)
