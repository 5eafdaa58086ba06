"""The Foxglove relay's cost per message, offline (no DDS): the shipped swing's messages, as
``swing-arm simulate`` writes them, logged :data:`REPEATS` times in a loop through
:class:`~swing_arm_ros.nodes.foxglove_relay.FoxgloveRelay` (foxglove-sdk's server), first
with no client and then with one subscribed to every channel (a minimal ``foxglove.sdk.v1``
client over websockets, on a thread of its own). The test of the relay
(test/test_foxglove.py) measures the same and asserts no time: the numbers are this
benchmark's.
"""

from __future__ import annotations

import json
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Callable

#: The protocol foxglove-sdk's server negotiates.
SUBPROTOCOL = 'foxglove.sdk.v1'
#: How often the swing's messages are logged per measurement.
REPEATS = 5


def _swing_messages(directory: Path) -> list[tuple[str, int, bytes]]:
    """(topic, log time ns, CDR bytes) of every message of a simulated shipped swing."""
    from ...bag.reader import iter_raw, open_bag
    from ...defaults import default_swing_path
    from ...model.swing.swing_file import load_swing
    from ..simulate import simulate

    path = directory / 'bag'
    simulate(load_swing(default_swing_path()), path)
    with open_bag(path) as reader:
        return [(conn.topic, t, bytes(data)) for conn, t, data in iter_raw(reader, path)]


class _Subscriber:
    """Subscribes to every channel the server advertises; counts Message Data frames."""

    def __init__(self, url: str) -> None:
        from websockets.sync.client import connect

        self.received = 0
        self._subscribed: set[int] = set()
        self._ws = connect(url, subprotocols=[SUBPROTOCOL], max_size=None, open_timeout=30)
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            for frame in self._ws:
                if isinstance(frame, str):
                    message = json.loads(frame)
                    if message.get('op') == 'advertise':
                        new = [c['id'] for c in message['channels']
                               if c['id'] not in self._subscribed]
                        self._subscribed.update(new)
                        self._ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                            {'id': i, 'channelId': i} for i in new]}))
                elif frame[:1] == b'\x01':  # Message Data
                    self.received += 1
        except ConnectionClosed:
            return

    def close(self) -> None:
        self._ws.close()
        self._thread.join(timeout=10)


def _us_per_message(relay: Any, messages: list, repeats: int) -> float:
    began = time.perf_counter()
    for _ in range(repeats):
        for topic, log_time, data in messages:
            relay.log(topic, data, log_time)
    return (time.perf_counter() - began) / (repeats * len(messages)) * 1e6


def _wait(condition: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise RuntimeError(f'Foxglove relay bench: no {what} within {timeout:g} s')
        time.sleep(0.02)


def relay_benchmark(repeats: int = REPEATS,
                    log: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    """Microseconds per message logged through the relay, without and with a client."""
    from ...messages import topics
    from ...nodes.foxglove_relay import FoxgloveRelay, pipeline_topics

    with tempfile.TemporaryDirectory() as directory:
        messages = _swing_messages(Path(directory))
    relay = FoxgloveRelay(pipeline_topics(), port=0)
    try:
        idle = _us_per_message(relay, messages, repeats)
        client = _Subscriber(relay.url)
        try:
            _wait(lambda: relay.subscriptions == len(topics.TOPICS), 30, 'subscriptions')
            busy = _us_per_message(relay, messages, repeats)
            seen = -1
            while seen != client.received:  # until the server has sent what it kept
                seen = client.received
                time.sleep(0.5)
        finally:
            client.close()
    finally:
        relay.close()
    result = {'messages': len(messages), 'repeats': repeats,
              'mean_bytes': sum(len(m[2]) for m in messages) / len(messages),
              'idle_us_per_message': idle, 'client_us_per_message': busy,
              'client_received': seen}
    log(f'  foxglove relay: {idle:.2f} us/message without a client, {busy:.2f} with one')
    return result


def format_relay(relay: dict[str, Any]) -> str:
    """The relay's line of the report."""
    return (f'\n**Foxglove relay, offline** (the shipped swing\'s {relay["messages"]} messages, '
            f'mean {relay["mean_bytes"]:.0f} B, logged {relay["repeats"]} times in a loop): '
            f'{relay["idle_us_per_message"]:.2f} us per message without a client, '
            f'{relay["client_us_per_message"]:.2f} us with one subscribed to every channel '
            f'({relay["client_received"]} of {relay["repeats"] * relay["messages"]} sent as '
            'fast as the loop logs them reached it).')
