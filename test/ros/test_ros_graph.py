"""The ROS plumbing between processes: env isolation, launcher, recorder, node base."""

import os
import signal
import sys
import time

import pytest
import rclpy
from rclpy.context import Context

from wpg_core.joints import JOINT_NAMES
from wpg_core.paths import PARAMS_DIR
from wpg_msgs_py.convert import joint_positions, time_to_ns
from wpg_msgs_py.topics import DIAGNOSTICS, JOINT_STATES
from wpg_ros.recording.mcap_io import channel_info, read_messages
from wpg_ros.runtime import env as wenv
from wpg_ros.runtime.node_base import WpgNode
from wpg_ros.runtime.parameters import load_params_section
from wpg_ros.runtime.processes import ProcessError, ProcessGroup
from wpg_testing.ros import HELPER_SCRIPT, HalDriver, Probe, ros_graph

#: these tests start processes (nodes, wpg): the multi-process part of the suite
pytestmark = pytest.mark.suite

# --------------------------------------------------------------------------- env


def test_env_isolation_values(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "7")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    monkeypatch.delenv("FASTRTPS_DEFAULT_PROFILES_FILE", raising=False)
    user = wenv.ros_env()  # a robot-network user's settings win
    assert user["ROS_DOMAIN_ID"] == "7" and user["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in user
    forced = wenv.ros_env(force=True)  # tests: always isolated
    assert forced["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert forced["RMW_IMPLEMENTATION"] == "rmw_fastrtps_cpp"
    assert 1 <= int(forced["ROS_DOMAIN_ID"]) <= 101
    assert forced["FASTRTPS_DEFAULT_PROFILES_FILE"] == forced["FASTDDS_DEFAULT_PROFILES_FILE"]
    assert os.path.isfile(forced["FASTRTPS_DEFAULT_PROFILES_FILE"])
    assert wenv.ros_env(42)["ROS_DOMAIN_ID"] == "42"
    with pytest.raises(ValueError, match="0..232"):
        wenv.ros_env(300)
    with wenv.ros_environment(55, force=True):
        assert os.environ["ROS_DOMAIN_ID"] == "55"
    assert os.environ["ROS_DOMAIN_ID"] == "7"


def test_fastdds_profile_is_localhost_only():
    import xml.etree.ElementTree as ET

    ns = {"d": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ET.parse(wenv.FASTDDS_PROFILE).getroot()
    assert [a.text for a in root.iterfind(".//d:interfaceWhiteList/d:address", ns)] == ["127.0.0.1"]
    assert root.find(".//d:useBuiltinTransports", ns).text == "false"
    assert {t.text for t in root.iterfind(".//d:transport_descriptor/d:type", ns)} == {
        "SHM",
        "UDPv4",
    }


def test_pick_domain_skips_used_domain():
    import socket

    d = wenv.pick_domain_id(seed=1234)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 7400 + 250 * d + 10))
        assert wenv.domain_in_use(d)
        assert wenv.pick_domain_id(seed=1234) != d


# --------------------------------------------------------------------------- processes


def test_stops_hanging_child_and_grandchild():
    hang = (
        "import signal, subprocess, sys, time\n"
        "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
        "signal.signal(signal.SIGTERM, signal.SIG_IGN)\n"
        "subprocess.Popen(['sleep', '600'])\n"
        "print('hanging', flush=True)\n"
        "time.sleep(600)\n"
    )
    with ProcessGroup(sigint_timeout=0.5, sigterm_timeout=0.5) as procs:
        p = procs.start("hang", [sys.executable, "-c", hang])
        procs.wait_for(lambda: "hanging" in p.output_tail(), 10, "the child to start")
        grandchildren = [int(x) for x in os.popen(f"pgrep -g {p.pid}").read().split()]
        assert len(grandchildren) >= 2
    assert p.returncode == -signal.SIGKILL
    for pid in grandchildren:  # gone, or a zombie waiting for whoever adopted it
        deadline = time.monotonic() + 5
        while _running(pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _running(pid)


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except FileNotFoundError:
        return False


def test_stops_children_on_exception_and_reports_dead_child():
    with pytest.raises(KeyboardInterrupt):
        with ProcessGroup(sigint_timeout=2) as procs:
            sleeper = procs.start("sleeper", [sys.executable, "-c", "import time; time.sleep(600)"])
            raise KeyboardInterrupt  # as a Ctrl-C in the launcher would
    assert sleeper.returncode is not None
    with ProcessGroup() as procs:
        procs.start(
            "crash",
            [
                sys.executable,
                "-c",
                "import sys; print('bad parameter xyz', file=sys.stderr); sys.exit(3)",
            ],
        )
        with pytest.raises(
            ProcessError, match=r"crash .* exited with status 3(.|\n)*bad parameter xyz"
        ):
            procs.wait_for(lambda: False, 10, "never")


def test_wait_for_nodes_and_two_process_pub_sub():
    """A child publishes /joint_commands, nao_hal runs in another, the test reads /joint_states."""
    with ros_graph() as (env, procs, probe):
        hal = HalDriver(probe)
        procs.start_node("wpg_ros.hal.nao_hal", params={"mode": "lockstep"})
        procs.start(
            "publisher",
            [
                sys.executable,
                str(HELPER_SCRIPT),
                "publish_commands",
                "--joint",
                "HeadYaw",
                "--value",
                "0.5",
            ],
        )
        procs.wait_for_nodes(["/nao_hal", "/command_publisher"], timeout=20)
        probe.spin_until(
            lambda: (
                bool(hal.states)
                and joint_positions(hal.states[-1])[JOINT_NAMES.index("HeadYaw")]
                == pytest.approx(0.5)
            ),
            what="HeadYaw at 0.5 on /joint_states",
        )
        assert list(hal.states[-1].name) == list(JOINT_NAMES)
    codes = {p.name: p.returncode for p in procs.processes}
    assert all(c is not None for c in codes.values())
    assert codes["nao_hal"] == 0, procs.processes[0].output_tail()


def test_wait_for_nodes_timeout_names_missing_node():
    with ros_graph() as (env, procs, probe):
        with pytest.raises(ProcessError, match="/not_there"):
            procs.wait_for_nodes(["/not_there"], timeout=0.5, node=probe.node)


# --------------------------------------------------------------------------- recorder


def test_recorder_process_writes_mcap(tmp_path):
    out = tmp_path / "rec.mcap"
    with ros_graph() as (env, procs, probe):
        procs.start_node("wpg_ros.hal.nao_hal", params={"mode": "realtime"})
        rec = procs.start_node(
            "wpg_ros.nodes.recorder",
            args=["--out", str(out), "--topics", "/joint_states", "/diagnostics", "/clock"],
        )
        states = probe.subscribe(JOINT_STATES)
        procs.wait_for_nodes(["/nao_hal", "/wpg_recorder"], timeout=20, node=probe.node)
        diags = probe.subscribe(DIAGNOSTICS)  # nao_hal's 1 Hz status: two, so one is recorded
        node = probe.node  # the recorder on the graph of both topics, then
        probe.spin_until(
            lambda: (
                node.count_subscribers("/joint_states") >= 2
                and node.count_subscribers("/diagnostics") >= 2
            ),
            what="the recorder",
        )
        # on the graph is not yet matched with nao_hal's writer (discovery is pairwise, slower on
        # a loaded machine): 3 s of states more, and 2 statuses
        base = len(states)
        probe.spin_until(
            lambda: len(states) > base + 300 and len(diags) >= 2,
            what="300 /joint_states and 2 /diagnostics",
        )
        assert rec.stop() == 0, rec.output_tail()
    info = channel_info(out)
    assert info["/joint_states"]["count"] > 0 and info["/diagnostics"]["count"] > 0
    assert "offered_qos_profiles" in info["/clock"]["metadata"]
    recs = [(t, m) for _, t, m in read_messages(out, topics=["/joint_states"])]
    log_times = [t for t, _ in recs]
    assert log_times == sorted(log_times) and log_times[0] > 1e18  # receive time (wall clock)
    stamps = [time_to_ns(m.header.stamp) for _, m in recs]
    assert stamps[0] % 10_000_000 == 0 and stamps == sorted(stamps)  # header: simulated time


# --------------------------------------------------------------------------- node base


def test_params_from_yaml_with_overrides():
    params = load_params_section(PARAMS_DIR / "nao_hal.yaml", "nao_hal")
    assert params["watchdog_periods"] == 3 and params["period"] == 0.01
    assert len(params["initial_posture"]) == 22
    with pytest.raises(KeyError, match="no section 'nope'"):
        load_params_section(PARAMS_DIR / "nao_hal.yaml", "nope")
    with wenv.ros_environment(force=True) as env:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
        try:
            from rclpy.parameter import Parameter

            node = WpgNode(
                "nao_hal",
                params_file=PARAMS_DIR / "nao_hal.yaml",
                context=ctx,
                parameter_overrides=[Parameter("mode", value="realtime")],
            )
            assert node.params["mode"] == "realtime" and node.params["watchdog_periods"] == 3
            assert list(node.get_parameter("initial_posture").value) == [0.0] * 22
            probe = Probe(ctx)
            diags = probe.subscribe(DIAGNOSTICS)
            probe.wait_for_subscribers(DIAGNOSTICS)
            node.diagnostics.update("WARN", "test warning", answer=42)
            probe.executor.add_node(node)
            probe.spin_until(lambda: any(d.status[0].message == "test warning" for d in diags))
            status = next(d.status[0] for d in diags if d.status[0].message == "test warning")
            assert status.level == b"\x01" and ("answer", "42") in [
                (kv.key, kv.value) for kv in status.values
            ]
            probe.close()
            node.destroy_node()
        finally:
            ctx.try_shutdown()


def test_diagnostics_publish_level_changes_at_once_and_throttle_chatty_messages():
    """A status whose message changes every tick (nao_hal's rate-limited joints) must not
    publish and log at 100 Hz; a new level, or an ERROR, goes out at once."""
    with wenv.ros_environment(force=True) as env:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
        try:
            node = rclpy.create_node("diag_throttle", context=ctx)
            now = [0.0]
            from wpg_ros.runtime.diagnostics import Diagnostics

            d = Diagnostics(node, period=1000.0, min_interval=0.5, clock=lambda: now[0])
            sent = []
            d.publish = lambda: sent.append((d.level, d.message))
            d.update("OK", "a")  # message change at t = 0: out
            for i in range(50):  # 50 new WARN messages within 0.49 s
                now[0] = 0.01 * i
                d.update("WARN", f"joints {i}")
            assert sent == [(b"\x00", "a"), (b"\x01", "joints 0")]  # the level change only
            now[0] = 0.6
            d.update("WARN", "joints 99")  # 0.5 s later: the new message goes out
            d.update("ERROR", "e1")  # a new level: at once
            d.update("ERROR", "e2")  # an ERROR message: at once
            assert sent[2:] == [(b"\x01", "joints 99"), (b"\x02", "e1"), (b"\x02", "e2")]
            d.update("ERROR", "e2")  # no change: nothing
            assert len(sent) == 5 and d.message == "e2"
            node.destroy_node()
        finally:
            ctx.try_shutdown()
