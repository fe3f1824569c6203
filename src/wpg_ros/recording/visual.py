"""What makes a recording Foxglove- and RViz-ready: the robot, its frames and its markers.

:class:`VisualRecording` writes, into a :class:`~wpg_ros.recording.mcap_io.McapRosWriter`:

* ``/robot_description`` (std_msgs/String, transient local): the URDF of ``wpg urdf``, once;
* ``/tf_static`` (tf2_msgs/TFMessage, transient local): the fixed frames ``r_sole``, ``l_sole``,
  ``head``, ``camera_top``, once;
* ``/tf``: ``world`` -> ``base`` and every link from the commanded configuration, per sample;
  the measured base (a simulator's or the robot's) as its own frame ``base_measured``;
* ``/wpg/markers/plan`` (latched): the footsteps coloured by side, the landmark, the obstacles,
  for each plan;
* ``/wpg/markers``: ZMP reference / preview / real / measured, CoM, the support polygon and the
  gaze ray, every ``marker_period_ns`` (10 Hz: a MarkerArray costs ~1.3 ms to build).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wpg_core.config import load_pattern_params
from wpg_core.model import NaoModel
from wpg_core.tf_tree import NaoTfTree, base_transform
from wpg_core.urdf import nao_urdf
from wpg_core.zmp_reference import build_timeline, support_polygon
from wpg_msgs_py import cdr
from wpg_msgs_py.convert import joint_positions
from wpg_msgs_py.markers import plan_markers, sample_markers
from wpg_msgs_py.pipeline import base_from_msg, plan_from_footsteps, sample_index
from wpg_msgs_py.tf import TF_QOS, TF_STATIC_QOS, TF_STATIC_TOPIC, TF_TOPIC, TF_TYPE, tf_message
from wpg_msgs_py.topics import MARKERS, PLAN_MARKERS, ROBOT_DESCRIPTION
from wpg_ros.recording.mcap_io import McapRosWriter

#: markers every 0.1 s of the walk
MARKER_PERIOD_NS = 100_000_000
MEASURED_BASE = "base_measured"


class VisualRecording:
    """The viewer topics of one recording (see the module docstring)."""

    def __init__(self, bag: McapRosWriter, nao: NaoModel, marker_period_ns=MARKER_PERIOD_NS):
        self.bag, self.nao, self.period = bag, nao, int(marker_period_ns)
        self.tree = NaoTfTree(nao.params)
        self._data = nao.model.createData()
        self._head = nao.frame_id["head"]
        self._next_markers = 0
        self._plan_count = 0
        for topic in (ROBOT_DESCRIPTION, MARKERS, PLAN_MARKERS):
            bag.add_topic(topic.name, topic.type, topic.qos)
        bag.add_topic(TF_TOPIC, TF_TYPE, TF_QOS)
        bag.add_topic(TF_STATIC_TOPIC, TF_TYPE, TF_STATIC_QOS)

    def start(self, stamp_ns: int = 0) -> None:
        """The robot and its fixed frames (once, at the start)."""
        from std_msgs.msg import String

        self.bag.write(ROBOT_DESCRIPTION.name, String(data=nao_urdf(self.nao.params)), stamp_ns)
        self.bag.write_raw(TF_STATIC_TOPIC, tf_message(stamp_ns, self.tree.static()), stamp_ns)

    def plan(self, footsteps, stamp_ns: int, landmark=None, obstacles=()) -> None:
        """A new plan: ``footsteps`` the soles (initial stance then steps, ``Footstep``s)."""
        msg = plan_markers(
            list(footsteps),
            self.nao.sole,
            landmark,
            obstacles,
            stamp_ns,
            previous_count=self._plan_count,
        )
        self._plan_count = len(footsteps)
        self.bag.write(PLAN_MARKERS.name, msg, stamp_ns)

    def sample(self, stamp_ns: int, q, points=None, support=None, landmark=None) -> None:
        """The robot at configuration ``q`` (29,) on /tf; when due, the markers of ``points``
        ({marker namespace: point}), the ``support`` polygon and the gaze ray to ``landmark``."""
        q = np.asarray(q, dtype=float)
        self.bag.write_raw(TF_TOPIC, tf_message(stamp_ns, self.tree.dynamic(q)), stamp_ns)
        if stamp_ns >= self._next_markers:
            self._next_markers = stamp_ns + self.period
            head = None
            if landmark is not None:  # the gaze ray starts at the head frame
                pin.framesForwardKinematics(self.nao.model, self._data, q)
                head = self._data.oMf[self._head].translation.copy()
            msg = sample_markers(stamp_ns, points, support, head, landmark)
            self.bag.write(MARKERS.name, msg, stamp_ns)

    def measured_base(self, stamp_ns: int, base) -> None:
        """The measured base pose (x, y, z, qx, qy, qz, qw) as frame ``base_measured``."""
        t = base_transform(np.asarray(base, dtype=float)[:7], child=MEASURED_BASE)
        self.bag.write_raw(TF_TOPIC, tf_message(stamp_ns, [t]), stamp_ns)


#: marker namespace of each recorded point topic
POINT_TOPICS = {
    "/wpg/zmp/reference": "zmp/reference",
    "/wpg/zmp/preview": "zmp/preview",
    "/wpg/zmp/real": "zmp/real",
    "/wpg/zmp/measured": "zmp/measured",
    "/wpg/com/reference": "com/reference",
    "/wpg/com/corrected": "com/corrected",
}
#: what the recorder listens to for the viewer topics
FEEDS = (
    "/joint_commands",
    "/wpg/base_pose",
    "/wpg/base_pose/measured",
    "/wpg/footsteps",
    "/wpg/obstacles",
    "/landmark",
    *POINT_TOPICS,
)


class LiveVisual:
    """:class:`VisualRecording` of a live run, fed the CDR bytes the recorder takes
    (``feed(topic, data, log_ns)``): /tf when the joint command and the base pose of a sample
    are both in, the plan's markers for each /wpg/footsteps and each /wpg/obstacles (the
    obstacles drawn with the plan), the points as they come."""

    def __init__(self, bag: McapRosWriter, nao: NaoModel, t_ns: int):
        self.visual = VisualRecording(bag, nao)
        self.visual.start(0)
        self.nao, self.t_ns = nao, t_ns
        self._joints: dict[int, np.ndarray] = {}
        self._base: dict[int, np.ndarray] = {}
        self.points: dict[str, np.ndarray] = {}
        self.landmark: np.ndarray | None = None
        self.timeline = None
        self.plan_start = 0
        self.footsteps: list = []
        self.obstacles: list[dict] = []

    def feed(self, topic: str, data: bytes, log_ns: int) -> None:
        try:
            self._feed(topic, data, log_ns)
        except (ValueError, KeyError):  # a bad message: the recording keeps it, no marker
            pass

    def _feed(self, topic: str, data: bytes, log_ns: int) -> None:
        if topic in POINT_TOPICS:
            self.points[POINT_TOPICS[topic]] = cdr.point_stamped_from(data)[2]
        elif topic == "/landmark":
            self.landmark = cdr.point_stamped_from(data)[2]
        elif topic == "/wpg/footsteps":
            plan = plan_from_footsteps(data)
            self.plan_start = sample_index(cdr.header_of(data)[0], self.t_ns)
            p = load_pattern_params()
            self.timeline = build_timeline(plan, p.timing, p.sample_time)
            self.footsteps = [*plan.initial.values(), *plan.steps]
            self.visual.plan(self.footsteps, log_ns, self.landmark, self.obstacles)
        elif topic == "/wpg/obstacles":
            from rclpy.serialization import deserialize_message

            from wpg_msgs_py.convert import obstacles_from_markers
            from wpg_msgs_py.topics import OBSTACLES

            self.obstacles = obstacles_from_markers(deserialize_message(data, OBSTACLES.type))
            self.visual.plan(self.footsteps, log_ns, self.landmark, self.obstacles)
        elif topic == "/wpg/base_pose/measured":
            stamp = cdr.header_of(data)[0]
            self.visual.measured_base(stamp, base_from_msg(data))
        elif topic in ("/joint_commands", "/wpg/base_pose"):
            stamp = cdr.header_of(data)[0]
            k = sample_index(stamp, self.t_ns)
            if topic == "/joint_commands":
                self._joints[k] = joint_positions(data)
            else:
                self._base[k] = base_from_msg(data)
            if k in self._joints and k in self._base:
                q = np.concatenate([self._base.pop(k), self._joints.pop(k)])
                for old in [j for j in self._joints if j < k]:
                    del self._joints[old]
                for old in [j for j in self._base if j < k]:
                    del self._base[old]
                self.visual.sample(stamp, q, self.points, self._support(k), self.landmark)

    def _support(self, k: int):
        if self.timeline is None or not 0 <= k - self.plan_start < self.timeline.n_samples:
            return None
        return support_polygon(self.timeline, k - self.plan_start, self.nao)
