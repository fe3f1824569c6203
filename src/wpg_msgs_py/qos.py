"""Explicit QoS profiles of the wpg topics, and their rosbag2 ``offered_qos_profiles`` YAML.

Choices (what a ROS 2 user expects, and what stays compatible with stock tools):

* ``LATCHED`` -- plans and the landmark (``/wpg/footsteps``, ``/landmark``): reliable,
  transient-local, keep-last 1. A node or RViz that starts late still gets the current plan.
  (A transient-local *subscriber* does not match a volatile publisher; subscribe with
  :func:`volatile` of it when you must accept any publisher.)
* ``GOAL`` -- goals and commands from users (``/goal_pose``, ``/cmd_vel``,
  ``/wpg/footstep_goals``): reliable, volatile, keep-last 5, the QoS of RViz's "2D Goal Pose"
  tool. A goal must not be replayed to a node that starts later.
* ``STREAM`` -- per-sample streams (joint commands/states, ZMP, CoM, base poses,
  diagnostics): reliable, volatile, keep-last 10 (rclpy's default profile). A reliable
  publisher also serves best-effort subscribers (e.g. a ``SensorDataQoS`` plotter).
* ``CLOCK`` -- ``/clock``: best-effort, volatile, keep-last 1, i.e. rclcpp's ``ClockQoS`` and
  the profile rclpy's ``TimeSource`` subscribes with; an old time sample is worthless.
"""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
GOAL = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=5,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
STREAM = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
CLOCK = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)

#: Internal per-sample streams between the suite's nodes (/wpg/stage1/*, /wpg/stage2/tasks,
#: /wpg/gaze/target, /wpg/zmp/real_stage1): reliable, keep-last 1000, deep enough for the
#: start-up burst of N_L + 2 stage-1 samples (a sample lost there would stall the pipeline),
#: and transient-local: discovery is pairwise, so on a loaded machine a reader may match a
#: writer after the first samples went out; it still gets them.
PIPELINE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

PROFILES = {
    "latched": LATCHED,
    "goal": GOAL,
    "stream": STREAM,
    "clock": CLOCK,
    "pipeline": PIPELINE,
}

#: RMW_DURATION_INFINITE as rosbag2 (Jazzy) writes it: {sec: 9223372036, nsec: 854775807}.
INFINITE_SEC, INFINITE_NSEC = divmod(0x7FFFFFFFFFFFFFFF, 10**9)


def deep(profile: QoSProfile, depth: int = 1000) -> QoSProfile:
    """A copy of ``profile`` keeping ``depth`` samples (for reliable readers and writers that
    must not lose a sample when the other side lags for a moment, e.g. the recorder; the depth
    does not change QoS matching). Best-effort / keep-last-1 profiles are returned unchanged."""
    if profile.reliability != ReliabilityPolicy.RELIABLE or profile.depth <= 1:
        return profile
    return QoSProfile(
        history=profile.history,
        depth=max(profile.depth, depth),
        reliability=profile.reliability,
        durability=profile.durability,
    )


def volatile(profile: QoSProfile) -> QoSProfile:
    """A copy of ``profile`` with volatile durability (matches any publisher's durability)."""
    return QoSProfile(
        history=profile.history,
        depth=profile.depth,
        reliability=profile.reliability,
        durability=DurabilityPolicy.VOLATILE,
    )


def _duration(d: Duration) -> tuple[int, int]:
    ns = d.nanoseconds
    if ns <= 0 or ns >= 0x7FFFFFFFFFFFFFFF:
        # rclpy's 0 ("unspecified": use the DDS default) is reported by the graph, and written
        # by rosbag2, as infinite.
        return INFINITE_SEC, INFINITE_NSEC
    return divmod(ns, 10**9)


def _policy(value, default_name: str) -> str:
    """rmw's short string of a policy (``rmw_qos_*_policy_to_str``), as rosbag2 v9 writes it."""
    name = value.name.lower()
    if name == "system_default":
        return default_name
    return name


def qos_to_dict(profile: QoSProfile) -> dict:
    """A profile as the dict rosbag2 (metadata version 9) serialises it."""
    return {
        "history": _policy(profile.history, "keep_last"),
        "depth": int(profile.depth),
        "reliability": _policy(profile.reliability, "reliable"),
        "durability": _policy(profile.durability, "volatile"),
        "deadline": dict(zip(("sec", "nsec"), _duration(profile.deadline))),
        "lifespan": dict(zip(("sec", "nsec"), _duration(profile.lifespan))),
        "liveliness": _policy(profile.liveliness, "automatic"),
        "liveliness_lease_duration": dict(
            zip(("sec", "nsec"), _duration(profile.liveliness_lease_duration))
        ),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def offered_qos_profiles_yaml(*profiles: QoSProfile) -> str:
    """The ``offered_qos_profiles`` channel-metadata string rosbag2 Jazzy writes.

    rosbag2 (``rosbag2_storage/qos.cpp``, metadata version 9) emits a YAML sequence, one map per
    publisher, with string enums (``keep_last``, ``reliable``, ``transient_local``,
    ``automatic``) and durations as ``{sec, nsec}``, dumped by yaml-cpp in block style::

        - history: keep_last
          depth: 10
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          ...
          avoid_ros_namespace_conventions: false

    rosbag2 only decodes string enums if the file's ``rosbag2`` metadata record says version 9
    (``wpg_ros.recording.mcap_io`` writes it). The true history/depth is written (rosbag2's recorder
    writes what the graph reports, ``unknown``/0); on replay rosbag2 resets history anyway.
    """
    if not profiles:
        return "[]"
    lines = []
    for p in profiles:
        d = qos_to_dict(p)
        lines.append(f"- history: {d['history']}")
        lines.append(f"  depth: {d['depth']}")
        lines.append(f"  reliability: {d['reliability']}")
        lines.append(f"  durability: {d['durability']}")
        for key in ("deadline", "lifespan"):
            lines += [f"  {key}:", f"    sec: {d[key]['sec']}", f"    nsec: {d[key]['nsec']}"]
        lines.append(f"  liveliness: {d['liveliness']}")
        lease = d["liveliness_lease_duration"]
        lines += [
            "  liveliness_lease_duration:",
            f"    sec: {lease['sec']}",
            f"    nsec: {lease['nsec']}",
        ]
        lines.append(
            "  avoid_ros_namespace_conventions: "
            + ("true" if d["avoid_ros_namespace_conventions"] else "false")
        )
    return "\n".join(lines)


def describe(profile: QoSProfile) -> str:
    """Short human form, e.g. ``reliable/transient_local/keep_last(1)``."""
    d = qos_to_dict(profile)
    return f"{d['reliability']}/{d['durability']}/{d['history']}({d['depth']})"
