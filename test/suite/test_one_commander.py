"""One commander: a second publisher on /joint_commands during a walk (valid names, 10 rad)
is refused by nao_hal with an ERROR and a hold, and `wpg demo`'s run fails on it."""

from __future__ import annotations

import sys

import pytest

from wpg_ros.runtime.launch import DemoError, run_suite
from wpg_testing.ros import HELPER_SCRIPT


def test_a_foreign_commander_fails_the_walk_and_holds(tmp_path):
    def intrude(procs, sample):
        procs.start(
            "intruder",
            [
                sys.executable,
                str(HELPER_SCRIPT),
                "publish_commands",
                "--joint",
                "HeadYaw",
                "--value",
                "10",
                "--duration",
                "20",
            ],
        )

    with pytest.raises(DemoError, match="publishers on /joint_commands") as info:
        run_suite(
            tmp_path,
            goal=(0.3, 0.0, 0.0),
            quiet=True,
            timeout=120.0,
            on_walking=intrude,
            on_walking_sample=20,
        )
    assert "holding the last safe posture" in str(info.value)
