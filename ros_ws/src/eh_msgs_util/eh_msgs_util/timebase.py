"""The bench's time base: integer ticks of a fixed period, and ROS stamps.

Plant time is kept as an integer tick count so that stamps are exact (no float
drift over long runs) and a command can name the tick it answers.
"""

from builtin_interfaces.msg import Time

TICK_PERIOD_NS = 1_000_000
TICK_PERIOD_S = TICK_PERIOD_NS * 1e-9
NS_PER_S = 1_000_000_000


def tick_to_ns(tick: int, period_ns: int = TICK_PERIOD_NS) -> int:
    return tick * period_ns


def tick_to_s(tick: int, period_ns: int = TICK_PERIOD_NS) -> float:
    return tick * period_ns / NS_PER_S


def ns_to_stamp(ns: int) -> Time:
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def stamp_to_ns(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


#: ``/clock`` carries plant time every this many ticks (100 Hz), as simulators and
#: ``ros2 bag play`` publish it: what follows sim time (a controller with
#: ``use_sim_time``) needs no more, and a message per tick costs every subscriber a
#: wake-up. The bench's own timing is the stamp on every per-tick message.
CLOCK_EVERY_TICKS = 10
