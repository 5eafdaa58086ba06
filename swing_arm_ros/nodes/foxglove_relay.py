"""Topics to the Foxglove app over its WebSocket protocol, with the ``foxglove-sdk`` server.

Each topic is a channel with ``message_encoding='cdr'`` and a ``ros2msg`` schema: the
message definition as rosbag2 stores it in MCAP (the type's own text, then each type it
uses after a line of '=' and ``MSG: pkg/Name``), so the app decodes our unchanged CDR bytes
as it decodes a ROS 2 bag. The server speaks the subprotocol ``foxglove.sdk.v1``; each
connected client is a sink of its own, and a message logged with no client subscribed is
dropped. Latched topics (/robot_description, /tf_static, /swing/knots, /swing/end) therefore
keep their last message here and send it to each client that subscribes to them, so an app
that connects mid-swing still draws the robot.

No rclpy here: :mod:`.foxglove_node` feeds it from DDS, ``swing-arm play --foxglove`` from a
bag's playback.
"""

from __future__ import annotations

import ipaddress
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

from ..errors import SwingArmError
from ..extras import require_extra
from ..messages.cdr import TYPESTORE
from ..messages.topics import TOPICS

#: Where the server listens unless told otherwise: this host only.
DEFAULT_HOST = '127.0.0.1'
DEFAULT_PORT = 8765


@dataclass(frozen=True)
class RelayTopic:
    """A topic to serve: name, ROS 2 type, message definition (ros2msg text), latched or not."""

    name: str
    msgtype: str
    msgdef: str
    latched: bool = False


def message_definition(msgtype: str) -> str:
    """The ros2msg text of a type (Jazzy's, from rosbags' typestore), as MCAP schemas hold it."""
    return TYPESTORE.generate_msgdef(msgtype, ros_version=2)[0]


def pipeline_topics(names: Iterable[str] | None = None) -> tuple[RelayTopic, ...]:
    """Our topics (default: all of :data:`~swing_arm_ros.messages.topics.TOPICS`)."""
    wanted = None if names is None else set(names)
    return tuple(RelayTopic(spec.name, spec.msgtype, message_definition(spec.msgtype),
                            spec.latched)
                 for spec in TOPICS if wanted is None or spec.name in wanted)


def bag_topics(path: Path | str, played: dict[str, Any]) -> tuple[RelayTopic, ...]:
    """The played topics of a bag (``BagPlayback.played``) with the bag's own definitions
    (those of our typestore for a bag that stored none)."""
    from ..bag.reader import open_bag

    definitions: dict[str, str] = {}
    with open_bag(path) as reader:
        for conn in reader.connections:
            if conn.topic in played and conn.msgtype == played[conn.topic].msgtype:
                text = getattr(conn.msgdef, 'data', '') or ''
                if text and conn.msgdef.format.name == 'MSG':
                    definitions.setdefault(conn.topic, text)
    found = []
    for name, topic in played.items():
        text = definitions.get(name)
        if text is None and topic.msgtype in TYPESTORE.types:
            text = message_definition(topic.msgtype)
        if text is not None:
            found.append(RelayTopic(name, topic.msgtype, text, topic.latched))
    return tuple(found)


def parse_address(text: str) -> tuple[str, int]:
    """``PORT`` (on 127.0.0.1), ``HOST:PORT`` or ``[IPV6]:PORT``; SwingArmError if not."""
    host, sep, port_text = text.rpartition(':')
    if not sep:
        host, port_text = DEFAULT_HOST, text
    elif host.startswith('[') and host.endswith(']'):
        host = host[1:-1]
    elif not host or ':' in host:
        raise SwingArmError(f'--foxglove {text!r}: expected [HOST:]PORT (IPv6 as [::1]:PORT)')
    try:
        port = int(port_text)
    except ValueError:
        raise SwingArmError(f'--foxglove {text!r}: the port must be a number') from None
    if not 0 <= port <= 65535:
        raise SwingArmError(f'--foxglove {text!r}: the port must be in 0..65535')
    if ':' in host:
        try:
            ipaddress.IPv6Address(host)
        except ValueError:
            raise SwingArmError(f'--foxglove {text!r}: {host} is not an IPv6 address') from None
    return host, port


class FoxgloveRelay:
    """A Foxglove WebSocket server with one channel per topic; ``log`` forwards CDR bytes.

    ``log`` is cheap when no client subscribes (the SDK drops the message); ``logged``
    counts the calls, ``log_seconds`` their wall time and ``log_cpu_seconds`` the calling
    thread's CPU time in them (the server's own threads send to the clients), for the
    per-message cost.
    """

    def __init__(self, topics: Sequence[RelayTopic], *, host: str = DEFAULT_HOST,
                 port: int = DEFAULT_PORT, name: str = 'swing_arm_ros') -> None:
        require_extra('foxglove', 'the Foxglove view')
        import foxglove

        self._lock = threading.Lock()
        self._latched_last: dict[str, tuple[bytes, int]] = {}
        self.topics = {t.name: t for t in topics}
        self.context = foxglove.Context()
        self.channels = {
            t.name: foxglove.Channel(t.name, message_encoding='cdr', context=self.context,
                                     schema=foxglove.Schema(name=t.msgtype, encoding='ros2msg',
                                                            data=t.msgdef.encode()))
            for t in topics}
        self._channel_topics = {channel.id(): name for name, channel in self.channels.items()}
        try:
            self.server = foxglove.start_server(name=name, host=host, port=port,
                                                server_listener=self, context=self.context)
        except Exception as exc:  # noqa: BLE001 - the SDK raises RuntimeError and others
            for channel in self.channels.values():
                channel.close()
            raise SwingArmError(f'cannot serve Foxglove on {host}:{port}: '
                                f'{str(exc).splitlines()[0] if str(exc) else exc}') from None
        self.host, self.port = host, self.server.port
        self.logged = 0
        self.log_seconds = self.log_cpu_seconds = 0.0
        self.subscriptions = 0

    @property
    def url(self) -> str:
        host = f'[{self.host}]' if ':' in self.host else self.host
        return f'ws://{host}:{self.port}'

    def log(self, topic: str, data: bytes, log_time_ns: int | None = None) -> None:
        """Forward one message (CDR bytes) to the clients subscribed to ``topic``."""
        began, began_cpu = time.perf_counter(), time.thread_time()
        channel = self.channels.get(topic)
        if channel is None:
            return
        log_time = time.time_ns() if log_time_ns is None else int(log_time_ns)
        if self.topics[topic].latched:
            with self._lock:
                self._latched_last[topic] = (data, log_time)
        channel.log(data, log_time=log_time)
        self.logged += 1
        self.log_seconds += time.perf_counter() - began
        self.log_cpu_seconds += time.thread_time() - began_cpu

    # ServerListener callbacks (called on the SDK's thread)

    def on_subscribe(self, client: Any, channel: Any) -> None:
        """Send a latched topic's last message to the client that just subscribed to it."""
        self.subscriptions += 1
        topic = self._channel_topics.get(channel.id)
        with self._lock:
            last = self._latched_last.get(topic) if topic is not None else None
        if last is not None:
            self.channels[topic].log(last[0], log_time=last[1], sink_id=client.id)

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        return None

    def close(self) -> None:
        """Stop the server (clients are disconnected) and close the channels."""
        self.server.stop()
        for channel in self.channels.values():
            channel.close()
