"""Progress of long commands (optimize, report): a tqdm bar on a terminal, a plain line now
and then where stderr is a pipe or a file, nothing when turned off."""

from __future__ import annotations

import io
import os

from swing_arm_ros.apps.progress import Progress


def test_a_pipe_gets_a_plain_line_now_and_then():
    stream = io.StringIO()
    bar = Progress('optimize', unit='it', stream=stream, every=0.0)
    for k in range(3):
        bar.note(f'cost {10 - k}')
        bar.update()
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 3 and '\r' not in stream.getvalue()
    assert lines[0].startswith('optimize: 1 it, cost 10, ') and lines[0].endswith(' s')
    assert lines[2].startswith('optimize: 3 it, cost 8, ')


def test_lines_are_spaced_and_count_against_the_total():
    stream = io.StringIO()
    bar = Progress('report figures', unit='fig', total=9, stream=stream, every=3600.0)
    assert list(bar.iterate(range(9))) == list(range(9))
    assert stream.getvalue() == ''  # nothing before the first interval has passed
    spaced = Progress('report figures', unit='fig', total=9, stream=stream, every=0.0)
    list(spaced.iterate(['a', 'b']))
    assert stream.getvalue().splitlines()[-1].startswith('report figures: 2/9 fig, ')


def test_a_terminal_gets_a_bar_and_a_disabled_one_nothing():
    leader, follower = os.openpty()  # a real terminal, as a person's
    with os.fdopen(follower, 'w') as terminal:
        bar = Progress('optimize', unit='it', stream=terminal)
        bar.note('cost 5')
        bar.update(2)
        bar.close()
    shown = _read_all(leader)
    assert 'optimize' in shown and '\r' in shown and 'cost 5' in shown
    quiet = io.StringIO()
    off = Progress('optimize', stream=quiet, enabled=False, every=0.0)
    off.update()
    off.close()
    assert quiet.getvalue() == ''


def _read_all(leader: int) -> str:
    """Everything the terminal was sent: a pty hands its output over in chunks, so read until
    the closed follower side ends it (EIO on Linux)."""
    chunks = []
    try:
        while chunk := os.read(leader, 65536):
            chunks.append(chunk)
    except OSError:
        pass
    finally:
        os.close(leader)
    return b''.join(chunks).decode()
