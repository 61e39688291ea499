# Copyright 2026 eh-bench maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""What the live view serves, whoever feeds it: the recorder (``eh-bench run --live``) or the live node.

A :class:`LiveServer` is the Foxglove SDK's WebSocket server with one channel per
bench topic, named as in a bag (``/bench/state``, ``/diagnostics``...), schema
``ros2msg``, messages ``cdr``: the bytes received, passed through undecoded. It is
given every message as it arrives (:meth:`LiveServer.tick_message` for the per-tick
topics and ``/clock``, :meth:`LiveServer.message` for the rest) and serves

* of the per-tick topics, the messages of the display ticks (multiples of
  ``every``);
* ``/bench/plot``, the named signals of ``eh_msgs_util.plot_channel`` (the same bytes
  the recorder writes into the bag), derived at that rate;
* every other message.

A message's log time is its tick's plant time, and the server tells clients the
plant time (the protocol's ``time`` capability), as a simulator does. The latched
topics (plant, controller and run descriptions, run status) and the events are sent
again to each new subscriber. When a new run starts (a new ``run_info``), clients
are told to start afresh.
"""

from __future__ import annotations

import ipaddress
from collections.abc import Callable

from . import bounded_json, plot_channel, topics
from .run_end import TERMINAL_STATES
from .timebase import TICK_PERIOD_NS

#: (topic, ROS message type) of every channel served besides ``/bench/plot``.
SERVED_TOPICS = (
    (topics.STATE, "sensor_msgs/msg/JointState"),
    (topics.COMMAND, "sensor_msgs/msg/JointState"),
    (topics.REFERENCE, "sensor_msgs/msg/JointState"),
    (topics.ESTIMATES, "sensor_msgs/msg/JointState"),
    (topics.TIMING, "sensor_msgs/msg/JointState"),
    (topics.TRUTH, "sensor_msgs/msg/JointState"),
    (topics.CLOCK, "rosgraph_msgs/msg/Clock"),
    (topics.DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray"),
    (topics.PLANT_INFO, "std_msgs/msg/String"),
    (topics.CONTROLLER_INFO, "std_msgs/msg/String"),
    (topics.RUN_INFO, "std_msgs/msg/String"),
    (topics.RUN_STATUS, "std_msgs/msg/String"),
    (topics.EVENTS, "std_msgs/msg/String"),
    (topics.RECORDER_PROGRESS, "std_msgs/msg/UInt64"),
)
LATCHED = (topics.PLANT_INFO, topics.CONTROLLER_INFO, topics.RUN_INFO, topics.RUN_STATUS)
#: The line logged once it serves; ``eh-bench run --live`` waits for it.
SERVING = "live view on ws://"
MAX_EVENTS_KEPT = 1000


class LiveServerError(RuntimeError):
    """The server could not start (an address it cannot bind, a port in use)."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (``localhost``, 127.0.0.0/8, ``::1``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def message_definition(msgtype: str) -> bytes:
    """The ``ros2msg`` schema of ``msgtype`` (with its dependencies), as rosbag2 writes it into MCAP."""
    from rosbags.typesys import get_typestore, Stores

    definition, _ = get_typestore(Stores.ROS2_JAZZY).generate_msgdef(msgtype, ros_version=2)
    return definition.encode()


class LiveServer:
    """Serves the bench over the Foxglove WebSocket protocol (module doc).

    ``resolve``: a node's ``resolve_topic_name`` (channels carry the names a bag has);
    ``warn``: where the warning for a non-loopback ``host`` goes. ``derive_plot``:
    derive ``/bench/plot`` from the ticks given; False for a feeder that derives it
    already at this rate (the recorder) and gives the samples (:meth:`plot_sample`).
    """

    def __init__(self, host: str, port: int, every: int, resolve: Callable[[str], str],
                 warn: Callable[[str], None], derive_plot: bool = True) -> None:
        import foxglove
        from foxglove.websocket import Capability, ServerListener

        self.every = every
        self.run_over = False
        self._resolve = resolve
        self._now_ns = 0
        self._latched: dict[str, bytes] = {}
        self._events: list[bytes] = []
        self.derives_plot = derive_plot
        self._deriver = plot_channel.PlotDeriver(every) if derive_plot else None
        schemas: dict[str, foxglove.Schema] = {}
        self._channels: dict[str, foxglove.Channel] = {}
        for topic, msgtype in (*SERVED_TOPICS, (topics.PLOT, plot_channel.MSGTYPE)):
            if msgtype not in schemas:
                schemas[msgtype] = foxglove.Schema(name=msgtype, encoding="ros2msg", data=message_definition(msgtype))
            self._channels[topic] = foxglove.Channel(resolve(topic), schema=schemas[msgtype], message_encoding="cdr")
        self._by_resolved = {resolve(topic): topic for topic in self._channels}
        server = self

        class Listener(ServerListener):
            def on_subscribe(self, client, channel) -> None:
                server._resend(channel.topic)

        if not is_loopback(host):
            warn(f"serving on {host}, not this machine only: anyone who reaches that address sees the "
                 f"bench (the Foxglove WebSocket protocol has no authentication or encryption)")
        try:
            self._server = foxglove.start_server(name="eh-bench", host=host, port=port,
                                                 capabilities=[Capability.Time], server_listener=Listener())
        except Exception as exc:  # the SDK raises its own error for a port in use or an address it cannot bind
            raise LiveServerError(f"cannot serve on {host}:{port} ({exc})") from None
        shown = "localhost" if host in ("127.0.0.1", "localhost") else host
        #: The line to log once serving (``SERVING`` + address).
        self.serving_line = (f"{SERVING}{shown}:{self._server.port} (Foxglove: Open connection, Foxglove "
                             f"WebSocket); per-tick topics and bench/plot at {1000.0 / every:g} Hz")

    @property
    def port(self) -> int:
        return self._server.port

    def tick_message(self, topic: str, tick: int, data: bytes) -> None:
        """A message of a per-tick topic or ``/clock`` of ``tick``: served if it is a display tick.

        Given in the order received, as the recorder derives ``bench/plot``.
        """
        if tick % self.every:
            return
        now_ns = tick * TICK_PERIOD_NS
        self._channels[topic].log(data, log_time=now_ns)
        if topic == topics.STATE and now_ns > self._now_ns:
            self._now_ns = now_ns
            self._server.broadcast_time(now_ns)
        kind = plot_channel.INPUT_TOPICS.get(topic)
        if kind is not None and self._deriver is not None:
            for sample in self._deriver.add(kind, tick, data):
                self.plot_sample(sample)

    def message(self, topic: str, data: bytes) -> None:
        """A message of any other topic, served at the current plant time."""
        if topic == topics.RUN_INFO and topics.RUN_INFO in self._latched:
            # The next run's description (a plant publishes one per run; two runs alike send the same
            # bytes). The first one seen describes the run already being served, and may arrive after
            # that run's first ticks (another subscription, another queue): it starts nothing.
            self._new_run()
        if topic in LATCHED:
            self._latched[topic] = data
        elif topic == topics.EVENTS:
            self._events = [*self._events[-(MAX_EVENTS_KEPT - 1):], data]
        self._channels[topic].log(data, log_time=self._now_ns)
        if topic == topics.RUN_STATUS:
            self._on_status(data)

    def close(self) -> None:
        self._server.stop()

    def plot_sample(self, sample: tuple[int, int, bytes]) -> None:
        """Serve one ``bench/plot`` sample, ``(tick, stamp_ns, cdr_bytes)`` as ``PlotDeriver`` gives it."""
        tick, _stamp_ns, data = sample
        self._channels[topics.PLOT].log(data, log_time=tick * TICK_PERIOD_NS)

    def _flush_plot(self) -> None:
        if self._deriver is not None:
            for sample in self._deriver.flush():
                self.plot_sample(sample)

    def _new_run(self) -> None:
        """A new run began: samples start again at tick 0, and clients forget the last run."""
        self._flush_plot()
        self._server.clear_session()
        if self._deriver is not None:
            self._deriver = plot_channel.PlotDeriver(self.every)
        self._now_ns = 0
        self._events = []
        self.run_over = False

    def _resend(self, resolved_topic: str) -> None:
        """Send the latched message (or the events) of a topic again, for a client that just subscribed."""
        topic = self._by_resolved.get(resolved_topic)
        if topic in self._latched:
            self._channels[topic].log(self._latched[topic], log_time=self._now_ns)
        elif topic == topics.EVENTS:
            for data in list(self._events):
                self._channels[topic].log(data, log_time=self._now_ns)

    def _on_status(self, data: bytes) -> None:
        from rclpy.serialization import deserialize_message
        from std_msgs.msg import String

        try:
            state = bounded_json.loads(deserialize_message(data, String).data).get("state")
        except (ValueError, AttributeError):
            return
        if state in TERMINAL_STATES:
            self._flush_plot()
            self.run_over = True
