"""Read a recorded walk (``run.mcap`` of ``wpg generate`` or ``wpg demo``) into one typed object.

:func:`read_run` is the one reader of ``run.mcap``: ``wpg demo``'s summary
(:func:`wpg_ros.recording.summary.summary_from_mcap`) and ``wpg simulate --run`` both use it.
Every stamped message is keyed by its sample index (``wpg_msgs_py.pipeline.sample_index`` of
its header stamp; a later message of the same sample replaces an earlier one).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from wpg_core.footsteps import FootstepPlan


class RecordingError(ValueError):
    """A recording whose content cannot be used (one line naming the topic)."""


@dataclass(frozen=True)
class RecordedRun:
    """What a ``run.mcap`` holds, per sample.

    ``series[topic][k]``: the value at sample k: ``/joint_commands`` (and the closed loop's
    ``/wpg/joint_commands/feedforward``) the 22 joint angles,
    ``/wpg/base_pose`` and ``/wpg/base_pose/measured`` (x, y, z, qx, qy, qz, qw), every
    PointStamped topic its (x, y, z). ``plan`` and ``plan_start``: the last ``/wpg/footsteps``
    (a FootstepPlan) and its start sample (its stamp / T); ``landmark``: the last
    ``/landmark``; ``obstacles``: the last ``/wpg/obstacles`` set (the contract's file form).
    """

    path: Path
    sample_ns: int
    series: dict[str, dict[int, np.ndarray]]
    plan: FootstepPlan | None = None
    plan_start: int | None = None
    landmark: np.ndarray | None = None
    obstacles: tuple[dict, ...] = field(default=())

    def topic(self, name: str) -> dict[int, np.ndarray]:
        """``series[name]``, empty if the topic has no message."""
        return self.series.get(name, {})


def read_run(path: str | os.PathLike, topics=None, sample_ns: int | None = None) -> RecordedRun:
    """Read ``path`` (every topic, or only ``topics``). ``sample_ns``: the sample period T in
    ns (default: ``params/pattern.yaml``'s ``sample_time``, as the node suite's).

    Raises :class:`RecordingError` for a message that cannot be converted (a non-finite or
    incomplete joint command or base pose, a footstep plan without steps), and the reader's
    own errors (``McapError``, ``OSError``) for a file that cannot be read.
    """
    from wpg_core.config import load_pattern_params
    from wpg_core.footsteps import FootstepError
    from wpg_msgs_py.convert import (
        joint_positions,
        obstacles_from_markers,
        point_from_msg,
        time_to_ns,
    )
    from wpg_msgs_py.pipeline import base_from_msg, period_ns, plan_from_footsteps, sample_index
    from wpg_ros.recording.mcap_io import read_messages

    t_ns = period_ns(load_pattern_params(None)) if sample_ns is None else int(sample_ns)
    series: dict[str, dict[int, np.ndarray]] = {}
    plan = start = landmark = None
    obstacles: tuple[dict, ...] = ()
    msg: Any
    for topic, _, msg in read_messages(path, topics):
        if topic == "/wpg/footsteps":
            try:
                plan = plan_from_footsteps(msg)
            except FootstepError as exc:
                raise RecordingError(f"{topic}: {exc}") from None
            start = sample_index(msg.header.stamp, t_ns)
            continue
        if topic == "/landmark":
            landmark = point_from_msg(msg)
            continue
        if topic == "/wpg/obstacles":
            obstacles = tuple(obstacles_from_markers(msg))
            continue
        if not hasattr(msg, "header"):
            continue
        try:
            if topic in ("/joint_commands", "/wpg/joint_commands/feedforward"):
                value = joint_positions(msg)
            elif topic in ("/wpg/base_pose", "/wpg/base_pose/measured"):
                value = base_from_msg(msg)
            elif hasattr(msg, "point"):
                value = point_from_msg(msg)
            else:
                continue
        except ValueError as exc:  # PipelineError is a ValueError
            raise RecordingError(
                f"{topic} at {time_to_ns(msg.header.stamp) * 1e-9:.3f} s: {exc}"
            ) from None
        series.setdefault(topic, {})[sample_index(msg.header.stamp, t_ns)] = value
    return RecordedRun(
        path=Path(path),
        sample_ns=t_ns,
        series=series,
        plan=plan,
        plan_start=start,
        landmark=landmark,
        obstacles=obstacles,
    )
