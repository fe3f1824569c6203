"""Every wpg topic (docs/interfaces.md) with its message type and QoS, in one table.

    from wpg_msgs_py.topics import ZMP_REFERENCE
    pub = node.create_publisher(ZMP_REFERENCE.type, ZMP_REFERENCE.name, ZMP_REFERENCE.qos)

Frames: poses and points are in ``world`` (``FRAME_WORLD``) unless a topic says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, Twist, WrenchStamped
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from .qos import CLOCK, GOAL, LATCHED, PIPELINE, STREAM

FRAME_WORLD = "world"
FRAME_BASE = "base"


def type_name(msg_type) -> str:
    """ROS 2 type name of a message class or instance, e.g. ``geometry_msgs/msg/PointStamped``."""
    cls = msg_type if isinstance(msg_type, type) else type(msg_type)
    pkg = cls.__module__.split(".")[0]
    return f"{pkg}/msg/{cls.__name__}"


@dataclass(frozen=True)
class Topic:
    """A topic of the wpg graph: absolute name, message class, offered QoS, meaning."""

    name: str
    type: type
    qos: QoSProfile
    doc: str = ""

    @property
    def type_name(self) -> str:
        return type_name(self.type)

    def __str__(self) -> str:
        return f"{self.name} [{self.type_name}]"


GOAL_POSE = Topic(
    "/goal_pose",
    PoseStamped,
    GOAL,
    "goal pose (x, y, theta) of the mid-stance frame in world (RViz 2D Goal Pose)",
)
CMD_VEL = Topic(
    "/cmd_vel", Twist, GOAL, "walk at a velocity (x forward, y left, yaw rate); all zeros: stop"
)
FOOTSTEP_GOALS = Topic(
    "/wpg/footstep_goals",
    PoseArray,
    GOAL,
    "explicit footsteps (sole poses in world) to walk, bypassing the planner",
)
LANDMARK = Topic("/landmark", PointStamped, LATCHED, "the landmark to look at")
FOOTSTEPS = Topic("/wpg/footsteps", PoseArray, LATCHED, "the footstep plan being executed")
ZMP_REFERENCE = Topic("/wpg/zmp/reference", PointStamped, STREAM, "sampled ZMP reference")
ZMP_PREVIEW = Topic(
    "/wpg/zmp/preview", PointStamped, STREAM, "ZMP of the cart-table model (ZMP_pc)"
)
ZMP_REAL = Topic("/wpg/zmp/real", PointStamped, STREAM, "multibody ZMP of the final motion")
COM_REFERENCE = Topic(
    "/wpg/com/reference", PointStamped, STREAM, "CoM from the first preview stage"
)
COM_CORRECTED = Topic("/wpg/com/corrected", PointStamped, STREAM, "CoM after the second stage")
BASE_POSE = Topic(
    "/wpg/base_pose", PoseStamped, STREAM, "pose of base in world that goes with /joint_commands"
)
BASE_POSE_MEASURED = Topic(
    "/wpg/base_pose/measured",
    PoseStamped,
    STREAM,
    "pose of base as measured (simulator truth or robot estimate)",
)
JOINT_COMMANDS = Topic(
    "/joint_commands", JointState, STREAM, "joint angle commands for the robot bridge, every sample"
)
JOINT_STATES = Topic(
    "/joint_states", JointState, STREAM, "measured joint angles, published by nao_hal"
)
DIAGNOSTICS = Topic("/diagnostics", DiagnosticArray, STREAM, "status and errors of every node")
#: Not in the contract's table: simulated time, published by nao_hal in lock-step.
CLOCK_TOPIC = Topic("/clock", Clock, CLOCK, "simulated time (nao_hal, lock-step)")

TOPICS: tuple[Topic, ...] = (
    GOAL_POSE,
    CMD_VEL,
    FOOTSTEP_GOALS,
    LANDMARK,
    FOOTSTEPS,
    ZMP_REFERENCE,
    ZMP_PREVIEW,
    ZMP_REAL,
    COM_REFERENCE,
    COM_CORRECTED,
    BASE_POSE,
    BASE_POSE_MEASURED,
    JOINT_COMMANDS,
    JOINT_STATES,
    DIAGNOSTICS,
    CLOCK_TOPIC,
)

# Internal topics of the node suite (not in the contract's table; docs/interfaces.md).
STAGE1_TASKS = Topic(
    "/wpg/stage1/tasks",
    MultiDOFJointTrajectory,
    PIPELINE,
    "stage-1 task stack of one sample: com, support sole, floating sole",
)
STAGE2_TASKS = Topic(
    "/wpg/stage2/tasks",
    MultiDOFJointTrajectory,
    PIPELINE,
    "stage-2 task stack of one sample (CoM_2 = CoM_1 + dCoM)",
)
STAGE1_JOINTS = Topic(
    "/wpg/stage1/joint_positions", JointState, PIPELINE, "joint angles of the stage-1 PIK"
)
STAGE1_BASE = Topic(
    "/wpg/stage1/base_pose", PoseStamped, PIPELINE, "pose of base in world of the stage-1 PIK"
)
GAZE_TARGET = Topic(
    "/wpg/gaze/target",
    PointStamped,
    PIPELINE,
    "the point the head aims at for one sample (head_tracker)",
)
ZMP_REAL_STAGE1 = Topic(
    "/wpg/zmp/real_stage1",
    PointStamped,
    PIPELINE,
    "multibody ZMP of the stage-1 motion (ZMP_real1)",
)
ZMP_MEASURED = Topic(
    "/wpg/zmp/measured",
    PointStamped,
    STREAM,
    "ZMP measured by the foot sensors (eqs. 2.112-2.115; zmp_estimator)",
)
#: An input beyond the contract: obstacles on the floor for footstep_planner (latched, like a map).
OBSTACLES = Topic(
    "/wpg/obstacles",
    MarkerArray,
    LATCHED,
    "obstacles on the floor: CYLINDER markers (circles), LINE_STRIP (convex polygons)",
)
#: Closed loop (wpg demo --closed-loop): pik_stage2's commands go here (its ``output_topic``),
#: the stabilizer corrects them onto /joint_commands.
JOINT_COMMANDS_FEEDFORWARD = Topic(
    "/wpg/joint_commands/feedforward",
    JointState,
    PIPELINE,
    "the feed-forward joint commands of pik_stage2, corrected by the stabilizer (closed loop)",
)
INTERNAL_TOPICS: tuple[Topic, ...] = (
    STAGE1_TASKS,
    STAGE2_TASKS,
    STAGE1_JOINTS,
    STAGE1_BASE,
    GAZE_TARGET,
    ZMP_REAL_STAGE1,
    ZMP_MEASURED,
    OBSTACLES,
    JOINT_COMMANDS_FEEDFORWARD,
)

# What nao_hal measures beyond the joints, when its backend has the sensors (MuJoCo, a robot).
FSR = Topic("/wpg/fsr", JointState, STREAM, "the 8 raw FSR forces (N) in effort, LoLA order")
FOOT_WRENCH = {
    side: Topic(
        f"/wpg/foot_wrench/{side}",
        WrenchStamped,
        STREAM,
        f"{side} foot load from its FSRs, {side[0]}_sole frame",
    )
    for side in ("left", "right")
}
IMU = Topic("/imu", Imu, STREAM, "torso IMU")
SENSOR_TOPICS: tuple[Topic, ...] = (FSR, *FOOT_WRENCH.values(), IMU)

# What the stabilizer node publishes every tick beside /joint_commands (stamp: the command's
# sample, as wpg simulate's sim.mcap; z = 0 for the planar points).
STAB_ZMP_COMMAND = Topic(
    "/wpg/stabilizer/zmp_command", PointStamped, STREAM, "ZMP command p_cmd of the DCM feedback"
)
STAB_ZMP_MEASURED = Topic(
    "/wpg/stabilizer/zmp_measured",
    PointStamped,
    STREAM,
    "the stabilizer's FSR ZMP at its estimated soles (eqs. 2.112-2.115)",
)
STAB_DCM = Topic("/wpg/stabilizer/dcm", PointStamped, STREAM, "measured DCM (capture point) xi")
STAB_DCM_REFERENCE = Topic(
    "/wpg/stabilizer/dcm_reference", PointStamped, STREAM, "the plan's DCM xi_ref"
)
STAB_BASE_ESTIMATE = Topic(
    "/wpg/stabilizer/base_estimate",
    PoseStamped,
    STREAM,
    "base pose estimated from the IMU and the support foot's kinematics",
)
STAB_ANKLE = Topic(
    "/wpg/stabilizer/ankle",
    JointState,
    STREAM,
    "ankle corrections (rad) added to the feed-forward: RAnklePitch RAnkleRoll LAnklePitch ...",
)
STABILIZER_TOPICS: tuple[Topic, ...] = (
    STAB_ZMP_COMMAND,
    STAB_ZMP_MEASURED,
    STAB_DCM,
    STAB_DCM_REFERENCE,
    STAB_BASE_ESTIMATE,
    STAB_ANKLE,
)


# What a viewer needs to draw the robot (Foxglove, RViz): written into every recording;
# /tf and /tf_static (tf2_msgs/TFMessage, which has no Python wheel) are wpg_msgs_py.tf's.
ROBOT_DESCRIPTION = Topic(
    "/robot_description",
    String,
    LATCHED,
    "the NAO's URDF (wpg urdf), latched like robot_state_publisher's",
)
MARKERS = Topic(
    "/wpg/markers",
    MarkerArray,
    STREAM,
    "ZMP reference/preview/real/measured, CoM, support polygon, gaze ray",
)
PLAN_MARKERS = Topic(
    "/wpg/markers/plan",
    MarkerArray,
    LATCHED,
    "the footsteps coloured by side, the landmark, the obstacles",
)
VISUAL_TOPICS: tuple[Topic, ...] = (ROBOT_DESCRIPTION, MARKERS, PLAN_MARKERS)

BY_NAME: dict[str, Topic] = {
    t.name: t
    for t in (*TOPICS, *INTERNAL_TOPICS, *SENSOR_TOPICS, *STABILIZER_TOPICS, *VISUAL_TOPICS)
}


def topic(name: str) -> Topic:
    """The contract topic called ``name`` (a leading ``/`` is optional)."""
    key = name if name.startswith("/") else "/" + name
    try:
        return BY_NAME[key]
    except KeyError:
        known = ", ".join(sorted(BY_NAME))
        raise KeyError(f"unknown wpg topic {name!r}; known topics: {known}") from None
