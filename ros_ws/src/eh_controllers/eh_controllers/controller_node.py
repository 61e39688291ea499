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

"""The controller node: hosts one control law and closes the loop over topics.

For every state message it reads the state of tick k, gives the law only the
signals the law declares it needs, publishes the command naming tick k, then the
reference and the law's adaptive estimates for the same tick
(``controller_tick.ControllerTick``, which the in-process simulation calls too).
Time is the plant's (the state's tick), so the law behaves identically in
lockstep, in real time and in the in-process simulation. It subscribes to the
state and the run's status, nothing else: never to ``bench/truth``. When the
plant's run has ended (``bench/run_status``) and its states have stopped
(``eh_msgs_util.run_end``: anyone may publish a status), the node ends too.

States are read from their CDR bytes and the three messages go out as CDR bytes
(``eh_msgs_util.cdr.JointStateCodec``): at 1 kHz, building and converting Python
message objects would cost more than the law.

Parameters (ROS 2 parameter file, ``controller: ros__parameters:``): every one is
declared with a descriptor (``ros2 param describe /controller <name>``), from
:class:`ControllerSettings` and the law's parameter class:

* the node settings (:class:`ControllerSettings`, read-only): ``controller``
  (declared first: it decides which law's parameters follow), ``law``, ``bench`` and
  ``preset`` (which tuning the law starts from), ``wait_for_command_subscribers``,
  ``wait_for_recorder``, and ``events``, the law changes scheduled during the run;
* the law's parameters, with the tuning's values as defaults; a file overrides them.
  Those the law can change while running are live: ``ros2 param set /controller
  lambda_per_s 8.0`` is checked by the law (``update_parameters``), applied before
  the next state is answered, and recorded on ``bench/events`` with the tick it acts
  on; the others (``runtime=False``) are read-only;
* ``reference.*``: the trajectory (``reference.type`` and its fields), read-only.

Real-time scheduling (``eh_msgs_util.realtime``): ``realtime_priority`` (49 by
default, one below the plant's 50: the plant's schedule goes first), ``realtime_scope``,
``cpu_affinity``, ``lock_memory``; what the process got is in ``bench/controller_info``
and ``/diagnostics``. ``eh-bench run`` passes 0 in lockstep.

A scheduled change (``events``) and a live one take the same path
(``law_events.LawSchedule``, inside ``ControllerTick``), so two lockstep runs with one
schedule are bit-identical and equal the in-process simulation. After a change the
node republishes ``bench/controller_info`` (it holds the gains).
"""

from __future__ import annotations

import dataclasses
import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from eh_msgs_util import qos, topics
from eh_msgs_util.cdr import JointStateCodec, deserialize_joint_state
from eh_msgs_util.contract import (
    ContractError,
    command_layout,
    decode_info,
    encode_info,
    estimates_layout,
    reference_layout,
    state_layout,
)
from eh_msgs_util.diagnostics import LOOP_TASK, OK, diagnostic_array, scheduling_summary, status_name
from eh_msgs_util.loop_stats import LoopStats
from eh_msgs_util.node_runtime import ParameterError, run_node
from eh_msgs_util.parameters import ParameterNode, plain_value
from eh_msgs_util.params import param
from eh_msgs_util.realtime import RealtimeSettings, check_cpu_list
from eh_msgs_util.run_end import RunEnd, status_refusal
from eh_msgs_util.timebase import ros_duration, TICK_PERIOD_NS, TICK_PERIOD_S
from eh_msgs_util.type_check import TopicTypeWatch

from .controller_tick import ControllerTick, warm_up
from .law_events import LawSchedule, law_events_from_json
from .registry import controller_names, controller_spec, make_law, tuning_preset
from .trajectories import trajectory_from_mapping

POLL_PERIOD_S = 0.02
DIAGNOSTICS_PERIOD_S = 1.0
#: One below the plant's (``plant_node.DEFAULT_REALTIME_PRIORITY``).
DEFAULT_REALTIME_PRIORITY = 49
#: States came this recently: publish the diagnostics after the next answer.
STATES_FLOWING_NS = 100_000_000
#: What the trajectory's parameters (``reference.*``) say in ``ros2 param describe``.
REFERENCE_DESCRIPTION = (
    "the reference trajectory: reference.type (eh_controllers.trajectories) and that type's fields; "
    "eh-bench run passes its scenario's"
)


@dataclasses.dataclass(frozen=True)
class ControllerSettings:
    """The controller node's own settings; the law's parameters are its parameter class's."""

    controller: str = param("asmc", choices=tuple(controller_names()), runtime=False,
                            doc="the registered controller (eh-bench list); decides which law's parameters follow")
    law: str = param("", empty=True, runtime=False,
                     doc="the law the parameter file is for, checked against the controller's (empty: not checked)")
    bench: str = param("", empty=True, runtime=False,
                       doc="the bench it drives: the law starts from the controller's tuning for it "
                           "(empty: the tuning the preset names, else the home bench's)")
    preset: str = param("", empty=True, runtime=False,
                        doc="the tuning preset the parameter file came from (informational; selects that tuning "
                            "when bench is empty)")
    wait_for_command_subscribers: int = param(
        1, 0, None, unit="1", runtime=False,
        doc="subscribe to the state only once bench/command has this many subscribers (plant, recorder)")
    wait_for_recorder: bool = param(False, runtime=False,
                                    doc="also wait for a subscriber on bench/reference and bench/estimates")
    events: str = param("", empty=True, runtime=False,
                        doc="JSON list of law changes [{time_s, set: {parameter: value}}], each applied at the "
                            "first tick with t >= time_s")


class ControllerNode(ParameterNode):
    runtime_hint = "while running, the law's parameters that are not read-only can change"

    def __init__(self) -> None:
        super().__init__("controller")
        try:
            settings = ControllerSettings(**self.declare_fields(ControllerSettings))
            self._realtime_request = RealtimeSettings(**self.declare_fields(
                RealtimeSettings, defaults={"realtime_priority": DEFAULT_REALTIME_PRIORITY}))
            check_cpu_list(self._realtime_request.cpu_affinity)
            spec = controller_spec(settings.controller)
            # which tuning the law starts from: what make_law reads from a parameter file
            naming = {key: value for key, value in (("law", settings.law), ("bench", settings.bench),
                                                    ("preset", settings.preset)) if value}
            tuned = make_law(spec.name, naming)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        law_values = self.declare_fields(type(tuned.params), defaults=tuned.params.to_mapping())
        reference_values = self.declare_group("reference", REFERENCE_DESCRIPTION)
        self.finish_declaring()
        try:
            self._law = make_law(spec.name, {**naming, **law_values})
            self._tuning = tuning_preset(spec.name, naming)
            self._trajectory = trajectory_from_mapping(reference_values)
            self._schedule = LawSchedule(self._law, law_events_from_json(settings.events, type(tuned.params)))
        except (TypeError, ValueError) as exc:
            raise ParameterError(str(exc)) from None
        warm_up(self._law, self._trajectory)
        self._settings = settings
        self._spec = spec
        self._scheduling: dict | None = None
        self._fifo_guard = None
        self._law_parameter_names = frozenset(law_values)
        self._required = tuple(self._law.required_signals)
        self._core: ControllerTick | None = None  # built from the first state: the bench's signal order

        self._command_layout = command_layout(self._law.command_name)
        self._reference_layout = reference_layout()
        self._estimates_layout = estimates_layout(tuple(self._law.estimates()))
        self._command_codec = JointStateCodec(self._command_layout.names)
        self._reference_codec = JointStateCodec(self._reference_layout.names)
        self._estimates_codec = JointStateCodec(self._estimates_layout.names)
        self._state_codec: JointStateCodec | None = None
        self._command_pub = self.create_publisher(JointState, topics.COMMAND, qos.SIGNAL_QOS)
        self._reference_pub = self.create_publisher(JointState, topics.REFERENCE, qos.SIGNAL_QOS)
        self._estimates_pub = self.create_publisher(JointState, topics.ESTIMATES, qos.SIGNAL_QOS)
        # Published once what the process got is known (realtime_applied, before the first spin):
        # a recorder that matched in between would otherwise record two.
        self._info_pub = self.create_publisher(String, topics.CONTROLLER_INFO, qos.LATCHED_QOS)
        self._events_pub = self.create_publisher(String, topics.EVENTS, qos.EVENTS_QOS)
        self._state_sub: Subscription | None = None
        self._run_end = RunEnd()
        self._status_sub = self.create_subscription(
            String, topics.RUN_STATUS, self._on_run_status, qos.LATCHED_QOS
        )
        self._rejected: set[str] = set()
        # Steady clock: under sim time a ROS timer would wait for /clock, which the
        # plant only starts publishing once this node is subscribed.
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self._poll = self.create_timer(POLL_PERIOD_S, self._on_poll, clock=steady)
        self._stats = LoopStats()
        self._state_type_watch = TopicTypeWatch(self, topics.STATE, "sensor_msgs/msg/JointState",
                                                sole_publisher="the plant")
        self._last_state_ns: int | None = None
        self._last_tick = -1
        self._diagnostics_pub = self.create_publisher(
            DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS_QOS
        )
        self._diagnostics_timer = self.create_timer(
            DIAGNOSTICS_PERIOD_S, self._on_diagnostics_timer, clock=steady
        )
        self._diagnostics_due = False
        self.get_logger().info(
            f"controller {spec.name} ({self._law.name}); waiting for "
            f"{settings.wait_for_command_subscribers} command subscriber(s)"
        )

    def realtime_settings(self) -> RealtimeSettings:
        return self._realtime_request

    def realtime_applied(self, record: dict, guard) -> None:
        """What the process got: in bench/controller_info (its first publication), and in /diagnostics."""
        self._scheduling = record
        self._fifo_guard = guard
        self._info_pub.publish(encode_info(self._info()))

    def finished(self) -> bool:
        last = self._last_state_ns
        return self._run_end.over(time.monotonic(), None if last is None else last * 1e-9)

    def exit_code(self) -> int:
        return 0

    def close(self) -> None:
        for publisher in (self._command_pub, self._reference_pub, self._estimates_pub, self._events_pub):
            publisher.wait_for_all_acked(timeout=ros_duration(1.0))

    def _on_run_status(self, msg: String) -> None:
        """The plant's run has ended (finished, stopped or aborted): nothing left to answer once its states stop.

        Before the first state, a status is a previous run's (latched) and says nothing of this one.
        """
        try:
            status = decode_info(msg, "run_status")
        except ContractError:
            return
        if self._last_tick < 0 or status_refusal(status) is not None:
            return
        first = self._run_end.status is None
        if self._run_end.take(status, time.monotonic()) and first:
            self.get_logger().info(f"the plant's run is {status.get('state')}; stopping after tick {self._last_tick} "
                                   f"once its states have stopped")

    def _on_poll(self) -> None:
        wanted = self._settings.wait_for_command_subscribers
        recorder = 1 if self._settings.wait_for_recorder else 0
        if (
            self._command_pub.get_subscription_count() >= wanted
            and self._reference_pub.get_subscription_count() >= recorder
            and self._estimates_pub.get_subscription_count() >= recorder
        ):
            self._poll.cancel()
            self._state_sub = self.create_subscription(
                JointState, topics.STATE, self._on_state, qos.SIGNAL_QOS, raw=True
            )
            self.get_logger().info("publishers matched; listening to the state")

    def _on_state(self, data: bytes) -> None:
        arrived_ns = time.monotonic_ns()
        codec = self._state_codec
        decoded = codec.decode(data) if codec is not None else None
        if decoded is None:  # the first state, or one not in the bench's own form
            try:
                decoded = self._decode_state(deserialize_joint_state(data, "state"))
            except ContractError as exc:
                text = str(exc)
                if text not in self._rejected:
                    self._rejected.add(text)
                    self.get_logger().error(f"rejected a message on {topics.STATE}: {text}")
                return
        tick, stamp_ns, values = decoded
        core = self._core
        assert core is not None  # built with the state codec, from the first state (_decode_state)
        records = core.apply_due_events(tick)
        if records:
            self._publish_events(tick, records)
        try:
            command, reference, estimates = core.answer(tick, values)
        except (ValueError, ArithmeticError) as exc:
            # A law refusing a state (a NaN from a sensor dropout, say) must not take
            # the node down: no command for this tick, and the plant's watchdog acts.
            self.get_logger().error(
                f"tick {tick}: the law did not answer: {exc}", throttle_duration_sec=1.0
            )
            return
        self._command_pub.publish(self._command_codec.encode(tick, stamp_ns, (command,)))
        self._reference_pub.publish(self._reference_codec.encode(tick, stamp_ns, reference))
        if self._estimates_layout.signals:
            self._estimates_pub.publish(self._estimates_codec.encode(tick, stamp_ns, estimates))
        done_ns = time.monotonic_ns()
        period_s = (arrived_ns - self._last_state_ns) * 1e-9 if self._last_state_ns is not None else None
        # A state that skips ticks means the controller missed some: count them as late.
        skipped = self._last_tick >= 0 and tick > self._last_tick + 1
        self._stats.add(period_s, (done_ns - arrived_ns) * 1e-9, late=skipped)
        self._last_state_ns, self._last_tick = arrived_ns, tick
        if self._run_end.status is not None:
            contradiction = self._run_end.refute(arrived_ns * 1e-9)
            if contradiction is not None:
                self.get_logger().warning(f"{contradiction}; answering on")
        if self._diagnostics_due:  # in the slack after an answer, not in the way of the next one
            self._diagnostics_due = False
            self._publish_diagnostics()

    def _on_diagnostics_timer(self) -> None:
        last = self._last_state_ns
        if last is not None and time.monotonic_ns() - last < STATES_FLOWING_NS and self._run_end.status is None:
            self._diagnostics_due = True
        else:
            self._publish_diagnostics()

    def accept_parameters(self, parameters) -> SetParametersResult:
        """A live change of the law: checked now by the law, applied before the next state is answered.

        Declared names of the right type and range only (``ParameterNode`` refused the rest).
        """
        changes = {}
        for parameter in parameters:
            if parameter.name not in self._law_parameter_names:
                return SetParametersResult(
                    successful=False, reason=f"{parameter.name} only takes effect at start-up; {self.runtime_hint}"
                )
            changes[parameter.name] = plain_value(parameter.value)
        try:
            self._schedule.add_live(changes)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _publish_events(self, tick: int, records: list) -> None:
        """Publish what changed at ``tick`` on bench/events, then the gains it acts with."""
        for record in records:
            record["stamp_ns"] = tick * TICK_PERIOD_NS
            self._events_pub.publish(encode_info(record))
            if record["action"] == "skipped":
                self.get_logger().warning(f"tick {tick}: law change skipped: {record['reason']}")
            else:
                self.get_logger().info(
                    f"tick {tick}: set {record['target']} = {record['value']!r} (was {record['previous']!r})"
                )
        changed = [record["target"] for record in records if record["action"] == "set"]
        if changed:
            self._info_pub.publish(encode_info(self._info()))
        # the parameters say what acts now: a scheduled change, or a live one the law skipped
        current = self._law.params.to_mapping()
        self.report_parameters({name: current[name] for name in self._law_parameter_names})

    def _publish_diagnostics(self) -> None:
        self._state_type_watch.check(time.monotonic())
        if self._last_state_ns is None:
            return
        summary = {
            **self._stats.take_summary(TICK_PERIOD_S),
            "tick": self._last_tick,
            "controller": self._spec.name,
            **scheduling_summary(self._scheduling, self._fifo_guard),
        }
        self._diagnostics_pub.publish(
            diagnostic_array(time.time_ns(), status_name(self, LOOP_TASK), self._spec.name, OK, "running", summary)
        )

    def _decode_state(self, msg: JointState):
        """Decode a state, learning the bench's signal order from the first one."""
        if self._core is None:
            names = list(msg.name)
            if not names or names[0] != "tick":
                raise ContractError(f"state: first name must be 'tick', got {names[:1]}")
            try:
                self._core = ControllerTick(self._law, self._trajectory, names[1:], self._schedule)
            except ValueError as exc:
                raise ContractError(f"state: {exc}") from None
            self._state_layout = state_layout(names[1:])
            self._state_codec = JointStateCodec(self._state_layout.names)
        sample = self._state_layout.decode(msg)
        return sample.tick, sample.stamp_ns, sample.values

    def _info(self) -> dict:
        return {
            "controller": self._spec.name,
            "law": self._law.name,
            "description": self._spec.description,
            "tuning": self._tuning,
            "required_signals": list(self._required),
            "command_name": self._law.command_name,
            "command_limits": list(self._law.command_limits),
            "estimate_bounds": {k: list(v) for k, v in self._law.estimate_bounds().items()},
            "parameters": self._law.config_mapping(),
            "reference": self._trajectory.describe(),
            "scheduling": self._scheduling,
        }


def main(args=None) -> int:
    return run_node(ControllerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
