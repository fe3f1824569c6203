"""recorder: an rclpy node that records contract topics into an MCAP file (rosbag2 layout).

Subscriptions are ``raw=True`` (the CDR bytes as received, nothing re-serialised) with each
topic's contract QoS, so latched topics (``/wpg/footsteps``, ``/landmark``) are received by a
late recorder too; ``/clock`` is best-effort. Log time = receive time on the node clock (the
simulated time if ``use_sim_time``, like ``ros2 bag record --use-sim-time``); header stamps are
untouched. The file is :class:`wpg_ros.recording.mcap_io.McapRosWriter`'s: complete on a stop
(SIGINT/SIGTERM: a signal never interrupts a write, see
:func:`wpg_ros.runtime.node_base.run_node`; the recorder writes the messages it had received,
takes no more and finishes the file), checked on close (what the file
holds, per topic, equals what was written; otherwise an error and exit status 1, and the file
stays ``<out>.tmp``). A recorder killed outright (SIGKILL) leaves ``<out>.tmp``:
``wpg bag recover <out>.tmp <out>`` keeps its whole messages.

Run: ``python -m wpg_ros.nodes.recorder --out run.mcap [--topics /joint_states /diagnostics]``
(default: every contract topic except /clock).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable
from pathlib import Path

from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from wpg_msgs_py.qos import deep
from wpg_msgs_py.topics import BY_NAME, CLOCK_TOPIC, TOPICS, Topic
from wpg_msgs_py.topics import topic as lookup
from wpg_ros.recording.mcap_io import McapRosWriter
from wpg_ros.recording.visual import FEEDS, LiveVisual
from wpg_ros.runtime.node_base import run_node

DEFAULT_TOPICS = tuple(t for t in TOPICS if t is not CLOCK_TOPIC)


class Recorder(Node):
    """Subscribe to ``topics`` and write every message to ``out`` (MCAP)."""

    def __init__(
        self,
        out: str,
        topics: Iterable[Topic | str] = DEFAULT_TOPICS,
        node_name: str = "wpg_recorder",
        visual: bool = False,
        **kwargs,
    ):
        super().__init__(node_name, **kwargs)
        self.topics = [t if isinstance(t, Topic) else lookup(t) for t in topics]
        self.counts = {t.name: 0 for t in self.topics}
        self.visual: LiveVisual | None = None
        try:
            self.writer = McapRosWriter(out)
        except BaseException:  # stopped while it opened the file: leave nothing behind
            Path(f"{out}.tmp").unlink(missing_ok=True)
            raise
        try:
            if visual:  # the robot, its frames and markers, from what is recorded
                from wpg_core.config import load_pattern_params
                from wpg_core.model import NaoModel
                from wpg_msgs_py.pipeline import period_ns

                t_ns = period_ns(load_pattern_params())
                self.visual = LiveVisual(self.writer, NaoModel(), t_ns)
            for t in self.topics:
                self.writer.add_topic(t.name, t.type, t.qos)
                self.create_subscription(
                    t.type, t.name, self._callback(t.name), deep(t.qos), raw=True
                )
        except BaseException:  # stopped or failed while starting: leave no file behind
            self.writer.abort()
            raise
        self.get_logger().info(f"recording {len(self.topics)} topics to {out}")

    def _callback(self, name: str):
        def on_message(data: bytes) -> None:
            stamp = self.get_clock().now().nanoseconds
            self.writer.write_raw(name, data, max(stamp, 0))
            self.counts[name] += 1
            if self.visual is not None and name in FEEDS:
                self.visual.feed(name, data, max(stamp, 0))

        return on_message

    def close(self) -> None:
        """Write the messages already received, take no more, finish and check the MCAP file
        (idempotent). (On a stop the received messages wait in the readers: a recorder behind
        a fast lock-step suite, the single-process one, would lose the walk's end.) Raises
        :class:`~wpg_ros.recording.mcap_io.McapError` if the file does not hold what was
        written (run_node: exit status 1)."""
        for sub in list(self.subscriptions):
            try:
                while (taken := sub.handle.take_message(sub.msg_type, True)) is not None:
                    sub.callback(taken[0])
            except Exception:  # the context is shut down: nothing left to take
                pass
            self.destroy_subscription(sub)
        path = self.writer.close()
        self.get_logger().info(
            f"wrote {self.writer.message_count} messages to {path} (checked: the file holds "
            "every message written)"
        )


def main(args: list[str] | None = None) -> int:
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(
        prog="python -m wpg_ros.nodes.recorder", description="record wpg topics into MCAP"
    )
    parser.add_argument("--out", required=True, help="MCAP file to write")
    parser.add_argument(
        "--topics",
        nargs="*",
        default=None,
        help=f"topics (default: all contract topics but /clock); known: "
        f"{' '.join(sorted(BY_NAME))}",
    )
    parser.add_argument(
        "--visual",
        action="store_true",
        help="also write /robot_description, /tf_static, /tf and the markers (from the "
        "recorded joints, base poses, plan and points) for Foxglove and RViz",
    )
    opts = parser.parse_args(remove_ros_args(argv)[1:])
    topics = DEFAULT_TOPICS if opts.topics is None else [lookup(t) for t in opts.topics]
    return run_node(lambda: Recorder(opts.out, topics, visual=opts.visual), argv)


if __name__ == "__main__":
    raise SystemExit(main())
