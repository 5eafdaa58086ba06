"""The one place for swing_arm_ros's exceptions.

Every error a user can cause (a bad file, a bad parameter, a bag path that exists) is a
:class:`SwingArmError`; its ``str`` is one line that says what was wrong and where, and the
command-line tools print that line and exit with status 2 instead of a traceback.
"""

from __future__ import annotations

from pathlib import Path


class SwingArmError(Exception):
    """Base class of every error a user's input can cause."""


class SwingFileError(SwingArmError):
    """A swing file (CSV of joint angles) that cannot be used.

    The message names the file, the line (1-based, as an editor shows it) and, where one is
    to blame, the column.
    """

    def __init__(self, path: Path | str, message: str, *, line: int | None = None,
                 column: str | None = None) -> None:
        self.path = Path(path)
        self.line = line
        self.column = column
        self.reason = message
        where = str(self.path)
        if line is not None:
            where += f', line {line}'
        if column is not None:
            where += f', column {column}'
        super().__init__(f'{where}: {message}')


class ArmModelError(SwingArmError):
    """Arm parameters (lengths, masses, centre-of-mass fractions, weights) that are invalid."""


class BagError(SwingArmError):
    """A bag that cannot be written or read."""


class OptimizationError(SwingArmError):
    """An optimization that cannot be set up (a bad cost, bound or impact time) or whose
    constraints no swing meets (swing-arm optimize)."""


class CaptureError(SwingArmError):
    """A motion capture (C3D, TRC) or its marker map that cannot be imported: a missing
    landmark, a gap too long to bridge, units the file does not state, a damaged file."""


class MissingExtraError(SwingArmError):
    """A job needs an optional set that ``make demo`` leaves out (:mod:`.extras`)."""
