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

"""The bench recorder: every bench topic into one rosbag2 bag (MCAP, zstd chunks).

It subscribes to the serialized messages (no decode on the hot path except the
tick of state and command, which it tracks to count what was lost), writes them
as they arrive, and closes the bag — index and ``metadata.yaml`` — when the
plant reports the run over and everything up to its last tick is in, or when
the process gets SIGINT/SIGTERM. A report of the run's end counts only once the
states have stopped (``eh_msgs_util.run_end``): any node may publish on
``bench/run_status``, and while states come the run goes on. What it received
against what the plant sent goes into the bag's ``custom_data`` under
``eh_bench.recorder``. A write the file system refuses (a full disk) ends the
recording at the next poll, with one log line and exit code 1; the bag keeps what
it holds to its last complete chunk (``BagWriter.failure``).

Every ``PROGRESS_EVERY_TICKS`` it publishes on ``bench/recorder_progress`` the
last tick up to which it holds both state and command; a lockstep plant waits
for it rather than run more than a fraction of the topics' history ahead, so a
loaded machine slows the run down instead of losing messages.

It also writes ``bench/plot`` (``eh_msgs_util.plot_channel``), derived from the
per-tick messages it records: the signals a person plots, by name, at a display
rate, so that Foxglove and PlotJuggler plot a recorded run with no layout work.
It is not counted among what the run sent: nothing published it.

Parameters (:class:`RecorderSettings`, declared with their descriptors, all read-only):
``output_dir`` (the bag directory to create; it must not exist), ``stop_when_run_finished``
(close and exit once the run is over), ``finish_grace_s`` (how long to wait for
stragglers after the run is over), ``plot_rate_hz`` (the rate of ``bench/plot``; 0:
none), and the real-time scheduling ones (``eh_msgs_util.realtime``; priority 0 by
default: the recorder is not in the loop); what its process got is in its summary.

A real-time plant under ``overrun_policy: skip`` publishes no state, truth or
``/clock`` for a tick it missed, only that tick's ``bench/timing`` record, flagged
(``contract.OVERRUN_SKIPPED``). The recorder reads the flag and counts those ticks
as skipped, not missing: they were never sent.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt64

from . import bounded_json, plot_channel, qos, topics
from .bag_writer import BagWriter
from .cdr import FirstPositionReader, PositionReader, clock_tick
from .live_server import LiveServer, LiveServerError
from .node_runtime import ParameterError, run_node
from .parameters import ParameterNode
from .contract import OVERRUN_SKIPPED, TIMING_SIGNALS
from .params import param
from .realtime import RealtimeSettings, check_cpu_list
from .run_end import RunEnd, status_refusal
from .tick_tracker import TickTracker
from .timebase import CLOCK_EVERY_TICKS, TICK_PERIOD_NS, TICK_PERIOD_S


def type_name(msg_class: type) -> str:
    """A message class's ROS type name, as a bag's metadata holds it: ``sensor_msgs/msg/JointState``."""
    return f"{msg_class.__module__.split('.')[0]}/msg/{msg_class.__name__}"


#: The per-tick named vectors, and the latched descriptions of the run.
SIGNAL_TOPICS = (topics.STATE, topics.COMMAND, topics.REFERENCE, topics.ESTIMATES, topics.TIMING, topics.TRUTH)
#: The exit code of a recording the file system stopped (a write refused: a full disk).
EXIT_BAG_WRITE_REFUSED = 1
DESCRIPTION_TOPICS = (topics.PLANT_INFO, topics.CONTROLLER_INFO, topics.RUN_INFO, topics.RUN_STATUS)
#: Every topic of a run: (topic, message class, its type name, the profile the publishers offer).
RECORDED_TOPICS = tuple(
    (topic, msg_class, type_name(msg_class), profile)
    for group, msg_class, profile in (
        (SIGNAL_TOPICS, JointState, qos.SIGNAL_QOS),
        ((topics.DIAGNOSTICS,), DiagnosticArray, qos.DIAGNOSTICS_QOS),
        ((topics.CLOCK,), Clock, qos.CLOCK_QOS),
        (DESCRIPTION_TOPICS, String, qos.LATCHED_QOS),
        ((topics.EVENTS,), String, qos.EVENTS_QOS),
    )
    for topic in group
)
RECORDER_SUMMARY_KEY = "eh_bench.recorder"
#: Tracked tick by tick; ``/clock`` comes every ``CLOCK_EVERY_TICKS`` ticks.
PER_TICK_TOPICS = (topics.STATE, topics.COMMAND, topics.REFERENCE, topics.ESTIMATES, topics.TIMING,
                   topics.TRUTH, topics.CLOCK)
#: Without these two no run is complete, whatever else arrived.
ESSENTIAL_TOPICS = (topics.STATE, topics.COMMAND)
PROGRESS_EVERY_TICKS = 50
#: Where a timing record says whether its tick was skipped (position[0] is the tick).
OVERRUN_POSITION = 1 + TIMING_SIGNALS.index("overrun")
#: What the recorder's subscription asks for, where it differs from what the publishers offer
#: (the bag's metadata keeps the offered profile, as rosbag2 does).
READER_QOS = {topics.DIAGNOSTICS: qos.DIAGNOSTICS_READER_QOS}


@dataclasses.dataclass(frozen=True)
class RecorderSettings:
    """The recorder node's settings."""

    output_dir: str = param("", empty=True, runtime=False, doc="the bag directory to create (must not exist)")
    stop_when_run_finished: bool = param(True, runtime=False, doc="close the bag and exit once the run is over")
    finish_grace_s: float = param(3.0, 0.0, math.inf, runtime=False,
                                  doc="how long to wait for stragglers once the run is over")
    plot_rate_hz: float = param(plot_channel.DEFAULT_RATE_HZ, 0.0, 1000.0, runtime=False,
                                doc="rate of the bench/plot samples written into the bag (0: none)")
    live_port: int = param(-1, -1, 65535, unit="1", runtime=False,
                           doc="also serve what is recorded live over the Foxglove WebSocket protocol on this TCP "
                               "port (0: any free port; -1: no live view)")
    live_host: str = param("127.0.0.1", runtime=False,
                           doc="address of the live view; 127.0.0.1 is this machine only (another is served with "
                               "a warning)")
    live_rate_hz: float = param(plot_channel.DEFAULT_RATE_HZ, 0.0, 1000.0, runtime=False,
                                doc="rate of the per-tick topics and of bench/plot in the live view")


class RecorderNode(ParameterNode):
    def __init__(self) -> None:
        super().__init__("recorder")
        settings = RecorderSettings(**self.declare_fields(RecorderSettings))
        try:
            self._realtime_request = RealtimeSettings(**self.declare_fields(RealtimeSettings))
            check_cpu_list(self._realtime_request.cpu_affinity)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        self._scheduling: dict | None = None
        self.finish_declaring()
        output_dir = settings.output_dir
        self._stop_when_finished = settings.stop_when_run_finished
        self._grace_s = settings.finish_grace_s
        if not output_dir:
            raise ParameterError("output_dir is required: the bag directory to create")
        try:
            self._bag = BagWriter(Path(output_dir))
        except (FileExistsError, OSError) as exc:
            raise ParameterError(f"output_dir: {exc}") from None
        # Every per-tick topic is followed; the run is complete when each one that
        # carried anything at all (a law may have no estimates) reached the last tick.
        self._trackers = {
            topic: TickTracker(CLOCK_EVERY_TICKS if topic == topics.CLOCK else 1)
            for topic in PER_TICK_TOPICS
        }
        #: Ticks the plant skipped (``overrun_policy: skip``): nothing but their timing was sent.
        self._skipped: set[int] = set()
        self._run_end = RunEnd()
        self._expected_last_tick: int | None = None
        self._complete_since: float | None = None
        #: States received by the last poll, and when that count last moved (the states' last arrival, to 50 ms).
        self._states_counted = 0
        self._states_moved_at: float | None = None
        self._done = False
        self._exit_code = 0
        self._start_plot(settings.plot_rate_hz)
        self._live = self._start_live(settings) if settings.live_port >= 0 else None
        self._recording_subscriptions = []
        for topic, msg_class, msgtype, profile in RECORDED_TOPICS:
            resolved = self.resolve_topic_name(topic)
            self._bag.add_topic(resolved, msgtype, profile)
            self._recording_subscriptions.append(
                self.create_subscription(
                    msg_class, topic, self._writer_for(resolved, topic), READER_QOS.get(topic, profile), raw=True
                )
            )
        self._progress_pub = self.create_publisher(UInt64, topics.RECORDER_PROGRESS, qos.SIGNAL_QOS)
        self._progress_sent = -1
        self._poll = self.create_timer(0.05, self._on_poll)
        self.get_logger().info(f"recording {len(RECORDED_TOPICS)} topics to {output_dir}")

    def _start_plot(self, rate_hz: float) -> None:
        """``bench/plot`` in the bag, derived at ``rate_hz`` (none at 0)."""
        self._plot = plot_channel.PlotDeriver(plot_channel.every_ticks(rate_hz)) if rate_hz > 0 else None
        self._plot_topic = self.resolve_topic_name(topics.PLOT)
        if self._plot is not None:
            self._bag.add_topic(self._plot_topic, plot_channel.MSGTYPE, qos.SIGNAL_QOS)

    def _start_live(self, settings: RecorderSettings) -> LiveServer:
        """The live view, served from what this node receives: the loop's publishers deliver to no one more."""
        rate = settings.live_rate_hz
        if rate <= 0 or not math.isfinite(rate):
            raise ParameterError(f"live_rate_hz must be above 0, got {rate:g}")
        every = plot_channel.every_ticks(rate)
        try:
            # At the bag's plot rate the samples this node writes are served as they are, not derived again.
            live = LiveServer(settings.live_host, settings.live_port, every, self.resolve_topic_name,
                              self.get_logger().warning, derive_plot=self._plot is None or self._plot.every != every)
        except LiveServerError as exc:
            raise ParameterError(f"live_port: {exc}") from None
        self.get_logger().info(live.serving_line)
        return live

    def _serving(self, serve):
        """``serve`` made harmless to the recording: the first error stops the live view, the bag goes on."""
        def guarded(*args) -> None:
            if self._live is None:
                return
            try:
                serve(*args)
            except Exception as exc:  # whatever the SDK raises, the bag matters more
                self.get_logger().error(f"the live view failed and stopped; recording goes on: {exc!r}")
                live, self._live = self._live, None
                try:
                    live.close()
                except Exception:
                    pass
        return guarded

    def _plot_input(self, topic: str):
        """What a per-tick topic's writer calls with each tick it recorded (None: not a plot input)."""
        kind = plot_channel.INPUT_TOPICS.get(topic)
        if self._plot is None or kind is None:
            return None
        every, add, write, plot_topic = self._plot.every, self._plot.add, self._bag.write, self._plot_topic
        serve = self._plot_server()

        def plot_input(tick: int, data: bytes) -> None:
            if tick % every == 0:
                for sample in add(kind, tick, data):
                    write(plot_topic, time.time_ns(), sample[2])
                    if serve is not None:
                        serve(sample)
        return plot_input

    def _plot_server(self):
        """Where this node's ``bench/plot`` samples are served too (None: the live view derives its own, or none)."""
        if self._live is None or self._live.derives_plot:
            return None
        return self._serving(self._live.plot_sample)

    def _flush_plot(self) -> None:
        if self._plot is not None:
            serve = self._plot_server()
            for sample in self._plot.flush():
                self._bag.write(self._plot_topic, time.time_ns(), sample[2])
                if serve is not None:
                    serve(sample)

    def _writer_for(self, resolved: str, topic: str):
        write = self._bag.write
        tracker = self._trackers.get(topic)

        if tracker is not None:
            if topic == topics.CLOCK:
                def read_tick(data: bytes) -> int:
                    return clock_tick(data, TICK_PERIOD_NS)
            else:
                first_position = FirstPositionReader()

                def read_tick(data: bytes) -> int:
                    return int(first_position(data))
            see = tracker.see
            report = self._report_progress if topic in ESSENTIAL_TOPICS else None
            plot_input = self._plot_input(topic)
            serve_tick = self._serving(self._live.tick_message) if self._live is not None else None
            live_every = self._live.every if self._live is not None else 0
            if topic == topics.TIMING:
                return self._timing_writer(resolved, tracker)

            def on_tick_message(data: bytes) -> None:
                write(resolved, time.time_ns(), data)
                try:
                    tick = read_tick(data)
                    see(tick)
                except (ValueError, OverflowError):
                    tracker.undecodable += 1
                    return
                if report is not None:
                    report()
                if plot_input is not None:
                    plot_input(tick, data)
                if serve_tick is not None and tick % live_every == 0:  # decimated here: 9 in 10 go no further
                    serve_tick(topic, tick, data)
            return on_tick_message

        serve = self._serving(lambda data: self._live.message(topic, data)) if self._live is not None else None

        # the run's description and status also steer the recorder
        follow = {topics.RUN_INFO: self._on_run_info, topics.RUN_STATUS: self._on_status}.get(topic)

        def on_message(data: bytes) -> None:
            write(resolved, time.time_ns(), data)
            if follow is not None:
                follow(deserialize_message(data, String).data)
            if serve is not None:
                serve(data)
        return on_message

    def _timing_writer(self, resolved: str, tracker: TickTracker):
        """Writes each timing record, follows its tick, and notes the ticks the plant skipped."""
        write, see, skipped = self._bag.write, tracker.see, self._skipped
        read = PositionReader(OVERRUN_POSITION)
        serve_tick = self._serving(self._live.tick_message) if self._live is not None else None
        live_every = self._live.every if self._live is not None else 0

        def on_timing(data: bytes) -> None:
            write(resolved, time.time_ns(), data)
            try:
                tick, overrun = read(data)
                see(int(tick))
            except (ValueError, OverflowError):
                tracker.undecodable += 1
                return
            if overrun == OVERRUN_SKIPPED:
                skipped.add(int(tick))
            if serve_tick is not None and int(tick) % live_every == 0:
                serve_tick(topics.TIMING, int(tick), data)
        return on_timing

    def _report_progress(self) -> None:
        state, command = self._trackers[topics.STATE], self._trackers[topics.COMMAND]
        if state.last is None or command.last is None:
            return
        held = min(state.last, command.last)
        if held - self._progress_sent >= PROGRESS_EVERY_TICKS:
            self._progress_sent = held
            progress = UInt64(data=held)
            self._progress_pub.publish(progress)
            if self._live is not None:
                self._serving(self._live.message)(topics.RECORDER_PROGRESS, serialize_message(progress))

    def _on_run_info(self, text: str) -> None:
        try:
            duration_s = float(bounded_json.loads(text).get("duration_s") or 0.0)
        except (AttributeError, TypeError, ValueError):
            return
        if duration_s > 0:
            self._expected_last_tick = round(duration_s / TICK_PERIOD_S) - 1

    def _on_status(self, text: str) -> None:
        try:
            status = bounded_json.loads(text)
        except ValueError as exc:
            self.get_logger().error(f"run status: {exc}: {text[:80]!r}")
            return
        refusal = status_refusal(status)
        if refusal is not None:
            self.get_logger().error(f"run status {refusal}: {text[:80]!r}")
            return
        self._run_end.take(status, time.monotonic())

    def _on_poll(self) -> None:
        if self._bag.failure is not None:
            self._stop_for_a_refused_write()
            return
        now = time.monotonic()
        counted = self._trackers[topics.STATE].received
        if counted != self._states_counted:
            self._states_counted, self._states_moved_at = counted, now
        if not self._stop_when_finished:
            return
        run_end = self._run_end
        if run_end.status is None:
            self._close_without_final_status()
            return
        if not run_end.over(now, self._states_moved_at):
            # States still come (or none has come yet): whoever said the run was over, it is not.
            contradiction = run_end.refute(self._states_moved_at)
            if contradiction is not None:
                self.get_logger().warning(f"{contradiction}; recording on")
            return
        last_tick = run_end.status.get("last_tick")
        complete = last_tick is None or last_tick < 0 or self._complete_through(last_tick)
        if complete or now - run_end.status_at_s > self._grace_s:
            self._done = True

    def _stop_for_a_refused_write(self) -> None:
        """The file system refused a write (a full disk): say so once, and end the recording now.

        Recording on could only drop messages; ending makes the runner stop the run,
        which keeps the partial bag, instead of a run that goes on unrecorded.
        """
        if self._done:
            return
        self._done = True
        self._exit_code = EXIT_BAG_WRITE_REFUSED
        failure = self._bag.failure
        assert failure is not None
        self.get_logger().error(
            f"cannot write the bag {self._bag.path / self._bag.file_name}: {failure.strerror or failure}; "
            f"recording stopped at state tick {self._trackers[topics.STATE].last} "
            "(the bag keeps what it holds up to its last complete chunk)"
        )

    def _close_without_final_status(self) -> None:
        """Close after the grace time, saying so, when every tick is in but the final status is not.

        The plant died, or exited before its final status was delivered. The bag's run
        status then stays 'running'.
        """
        last_tick = self._expected_last_tick
        if last_tick is None or not self._complete_through(last_tick):
            self._complete_since = None
            return
        now = time.monotonic()
        if self._complete_since is None:
            self._complete_since = now
        elif now - self._complete_since > self._grace_s:
            self.get_logger().warning(
                f"every tick up to {last_tick} is recorded but the plant's final status did not "
                f"arrive within {self._grace_s:g} s; closing the bag"
            )
            self._done = True

    def _complete_through(self, last_tick: int) -> bool:
        return all(
            tracker.complete_through(last_tick, self._not_sent(topic))
            for topic, tracker in self._trackers.items()
            if topic in ESSENTIAL_TOPICS or tracker.received
        )

    def _not_sent(self, topic: str) -> set[int]:
        """The ticks nothing was sent for on ``topic``: those the plant skipped (its timing is sent)."""
        return set() if topic == topics.TIMING else self._skipped

    def realtime_settings(self) -> RealtimeSettings:
        return self._realtime_request

    def realtime_applied(self, record: dict, _guard) -> None:
        self._scheduling = record

    def finished(self) -> bool:
        return self._done

    def exit_code(self) -> int:
        return self._exit_code

    def close(self) -> None:
        summary = {
            "topics": dict(self._bag.counts.items()),
            "ticks": {topic: tracker.summary(self._not_sent(topic)) for topic, tracker in self._trackers.items()},
            "run_status": self._run_end.status,
            "skipped_ticks": len(self._skipped),
            "scheduling": self._scheduling,
        }
        last_tick = (self._run_end.status or {}).get("last_tick")
        if isinstance(last_tick, int) and last_tick >= 0:
            summary["expected_ticks"] = last_tick + 1
            summary["complete"] = self._complete_through(last_tick)
        self._flush_plot()
        summary["topics"] = dict(self._bag.counts.items())
        self._bag.set_custom_data(RECORDER_SUMMARY_KEY, json.dumps(summary, sort_keys=True))
        self._bag.close()
        if self._live is not None:
            try:
                self._live.close()
            except Exception as exc:  # the bag is closed already; say so and end as the recording did
                self.get_logger().error(f"the live view did not close cleanly: {exc!r}")
            else:
                self.get_logger().info("live view closed")
        state = self._trackers[topics.STATE].summary()
        if self._bag.failure is not None:
            self.get_logger().error(
                f"bag closed unfinished, after a refused write: {state['received']} states received, "
                f"{self._bag.dropped} messages not written"
            )
            return
        self.get_logger().info(
            f"bag closed: {state['received']} states (missing {state['missing']}), "
            f"{self._trackers[topics.COMMAND].received} commands"
        )


def main(args=None) -> int:
    return run_node(RecorderNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
