"""/tf and /tf_static (tf2_msgs/msg/TFMessage, CDR written by hand in wpg_msgs_py.tf) decoded by
independent decoders: rosbags with the type registered from the .msg texts of the schema we
write, and, inside an MCAP written by McapRosWriter, rosbags' AnyReader and mcap_ros2 (which
both decode from the file's schema). The walk's MarkerArrays round-trip through
rclpy.serialization and through an MCAP."""

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from visualization_msgs.msg import Marker, MarkerArray

from wpg_core.footsteps import Footstep, initial_stance
from wpg_core.model import NaoModel
from wpg_core.tf_tree import NaoTfTree
from wpg_msgs_py import markers as mk
from wpg_msgs_py import schemas
from wpg_msgs_py.tf import (
    TF_QOS,
    TF_STATIC_QOS,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    TF_TYPE,
    tf_message,
    tf_message_from,
)
from wpg_ros.recording.mcap_io import McapRosWriter, serialize

STAMP = 12 * 1_000_000_000 + 340_000_000


@pytest.fixture(scope="module")
def tree():
    return NaoTfTree()


def _q(rng):
    nao = NaoModel()
    q = np.zeros(29)
    q[:3] = rng.uniform(-1, 1, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.uniform(nao.lower, nao.upper)
    return q


def _typestore_from_schema():
    """An EMPTY rosbags store with every type of our TFMessage schema text registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    text = schemas.msg_definition(TF_TYPE)
    sections = text.split("\n" + schemas.SEPARATOR)
    types = get_types_from_msg(sections[0], TF_TYPE)
    for sec in sections[1:]:
        head, _, body = sec.partition("\n")
        assert head.startswith("MSG: ")
        pkg, name = head[5:].split("/")
        types.update(get_types_from_msg(body, f"{pkg}/msg/{name}"))
    store.register(types)
    return store


def _check(decoded, transforms, stamp_ns):
    assert len(decoded) == len(transforms)
    for msg, (parent, child, t, r) in zip(decoded, transforms):
        assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == stamp_ns
        assert msg.header.frame_id == parent and msg.child_frame_id == child
        tr = msg.transform.translation
        rot = msg.transform.rotation
        assert [tr.x, tr.y, tr.z] == list(t)  # bit-exact doubles
        assert [rot.x, rot.y, rot.z, rot.w] == list(r)


def test_schema_and_hash():
    text = schemas.msg_definition(TF_TYPE)
    assert text.startswith("geometry_msgs/TransformStamped[] transforms\n")
    for dep in ("geometry_msgs/TransformStamped", "geometry_msgs/Transform", "std_msgs/Header"):
        assert f"MSG: {dep}\n" in text
    # the hash algorithm reproduces the shipped hashes; TFMessage's is Jazzy's
    assert schemas.type_hash(TF_TYPE).startswith("RIHS01_e369d0f05a23ae52508854")
    import json

    for t in ("geometry_msgs/msg/TransformStamped", "sensor_msgs/msg/JointState"):
        pkg, _, name = t.split("/")
        path = schemas._find(pkg, "msg", name, ".json")
        data = json.loads(path.read_text())
        assert schemas.rihs01(data["type_description_msg"]) == schemas.type_hash(t)


def test_tf_message_decodes_with_rosbags(tree, rng):
    from rosbags.typesys import Stores, get_typestore

    q = _q(rng)
    for transforms, stamp in ((tree.dynamic(q), STAMP), (tree.static(), 0), ([], 5)):
        data = tf_message(stamp, transforms)
        for store in (_typestore_from_schema(), get_typestore(Stores.ROS2_JAZZY)):
            msg = store.deserialize_cdr(data, TF_TYPE)  # rosbags refuses trailing bytes
            _check(msg.transforms, transforms, stamp)
            assert store.serialize_cdr(msg, TF_TYPE).tobytes() == data  # byte-exact
        # our own reader
        got = tf_message_from(data)
        assert [(s, p, c) for s, p, c, _, _ in got] == [(stamp, t[0], t[1]) for t in transforms]
        for (_, _, _, t, r), want in zip(got, transforms):
            assert list(t) == list(want[2]) and list(r) == list(want[3])


def test_tf_in_mcap(tmp_path, tree, rng):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    path = tmp_path / "run.mcap"
    qs = [_q(rng) for _ in range(5)]
    with McapRosWriter(path) as bag:
        bag.write_raw(
            TF_STATIC_TOPIC, tf_message(0, tree.static()), 0, msg_type=TF_TYPE, qos=TF_STATIC_QOS
        )
        for k, q in enumerate(qs):
            bag.write_raw(
                TF_TOPIC,
                tf_message(k * 10_000_000, tree.dynamic(q)),
                k * 10_000_000,
                msg_type=TF_TYPE,
                qos=TF_QOS,
            )
    got: dict[str, list] = {}
    with AnyReader([path]) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert conns[TF_TOPIC].msgtype == TF_TYPE
        assert conns[TF_STATIC_TOPIC].ext.offered_qos_profiles[0].durability.name == (
            "TRANSIENT_LOCAL"
        )
        for conn, t, raw in reader.messages():
            got.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    _check(got[TF_STATIC_TOPIC][0][1].transforms, tree.static(), 0)
    assert [t for t, _ in got[TF_TOPIC]] == [k * 10_000_000 for k in range(5)]
    for k, (_, msg) in enumerate(got[TF_TOPIC]):
        _check(msg.transforms, tree.dynamic(qs[k]), k * 10_000_000)
    # mcap_ros2 decodes from the file's schema text alone
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = list(reader.iter_decoded_messages(topics=[TF_TOPIC]))
    assert len(decoded) == 5
    assert decoded[0].schema.name == TF_TYPE
    assert decoded[0].channel.metadata["topic_type_hash"] == schemas.type_hash(TF_TYPE)
    _check(decoded[2].decoded_message.transforms, tree.dynamic(qs[2]), 20_000_000)


def _plan_footsteps():
    init = initial_stance()
    return [
        init["right"],
        init["left"],
        Footstep("left", 0.05, 0.06, 0.3),
        Footstep("right", 0.1, -0.05, 0.5),
    ]


def test_footstep_markers_equal_the_plan():
    nao = NaoModel()
    steps = _plan_footsteps()
    arr = mk.plan_markers(
        steps,
        nao.sole,
        landmark=[1, 1, 0.5],
        obstacles=[{"circle": {"center": [0.6, 0.0], "radius": 0.1}}],
    )
    boxes = [m for m in arr.markers if m.ns == "footsteps"]
    lines = [m for m in arr.markers if m.ns == "footstep_outlines"]
    assert [m.id for m in boxes] == [m.id for m in lines] == list(range(len(steps)))
    for f, box, line in zip(steps, boxes, lines):
        corners = f.to_world(nao.sole.corners(f.side))
        pts = np.array([[p.x, p.y] for p in line.points])
        np.testing.assert_allclose(pts[:4], corners, atol=1e-12)
        np.testing.assert_allclose(pts[4], corners[0], atol=1e-12)
        # the box: centre and yaw map its local corners onto the same rectangle
        yaw = 2 * np.arctan2(box.pose.orientation.z, box.pose.orientation.w)
        c, s = np.cos(yaw), np.sin(yaw)
        hx, hy = 0.5 * box.scale.x, 0.5 * box.scale.y
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        got = local @ np.array([[c, -s], [s, c]]).T + [box.pose.position.x, box.pose.position.y]
        np.testing.assert_allclose(got, corners, atol=1e-12)
        assert box.color.r == pytest.approx(mk.SIDE_COLORS[f.side][0])
        assert box.header.frame_id == line.header.frame_id == "world"
    assert {m.ns for m in arr.markers} == {
        "footsteps",
        "footstep_outlines",
        "landmark",
        "obstacles",
    }
    assert all(m.action == Marker.ADD for m in arr.markers)
    # a shorter plan deletes the ids it no longer has
    arr2 = mk.plan_markers(steps[:2], nao.sole, previous_count=len(steps))
    deleted = {(m.ns, m.id) for m in arr2.markers if m.action == Marker.DELETE}
    assert deleted == {(ns, i) for ns in ("footsteps", "footstep_outlines") for i in (2, 3)}


def test_marker_arrays_round_trip(tmp_path):
    from rosbags.highlevel import AnyReader

    nao = NaoModel()
    plan = mk.plan_markers(
        _plan_footsteps(),
        nao.sole,
        landmark=[1, 1, 0.5],
        obstacles=[{"polygon": [[0.3, 0.3], [0.5, 0.3], [0.4, 0.45]]}],
    )
    sample = mk.sample_markers(
        STAMP,
        {
            "zmp/reference": [0.01, 0.02],
            "zmp/preview": [0.0, 0.03],
            "zmp/real": [0, 0, 0],
            "zmp/measured": [np.nan, np.nan],
            "com/reference": [0, 0.01, 0.25],
            "com/corrected": [0, 0.0, 0.25],
        },
        support_polygon=nao.sole.corners("left"),
        head=[0.0, 0.0, 0.4],
        landmark=[1, 1, 0.5],
    )
    ns = {(m.ns, m.id): m for m in sample.markers}
    assert ("zmp/measured", 0) not in ns  # a non-finite point is skipped
    assert ns[("gaze", 0)].type == Marker.ARROW
    assert [p.z for p in ns[("gaze", 0)].points] == [0.4, 0.5]
    assert ns[("zmp/reference", 0)].pose.position.y == 0.02
    assert len(ns[("support_polygon", 0)].points) == 5
    for arr in (plan, sample):
        data = serialize(arr)
        back = deserialize_message(data, MarkerArray)
        assert back == arr
    path = tmp_path / "markers.mcap"
    with McapRosWriter(path) as bag:
        bag.write("/wpg/markers/plan", plan, 0)
        bag.write("/wpg/markers", sample, STAMP)
    with AnyReader([path]) as reader:
        msgs = {c.topic: reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()}
    got = msgs["/wpg/markers"].markers
    assert [(m.ns, m.id, m.type) for m in got] == [(m.ns, m.id, m.type) for m in sample.markers]
    assert got[0].header.stamp.sec == 12 and got[0].header.stamp.nanosec == 340_000_000
