"""DDS isolation for every wpg launcher and test.

Each run gets its own ROS 2 graph on this machine:

* ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (Jazzy's replacement of ``ROS_LOCALHOST_ONLY``);
* ``FASTRTPS_DEFAULT_PROFILES_FILE`` and ``FASTDDS_DEFAULT_PROFILES_FILE`` =
  ``params/fastdds_localhost.xml`` (shared memory + UDPv4 on 127.0.0.1 only, no builtin
  transports);
* ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp`` (the only RMW the PyPI wheels ship);
* ``ROS_DOMAIN_ID``: a domain of its own, picked in 1..101 from the pid and checked free on
  this machine (see :func:`pick_domain_id`);
* ``OPENBLAS_NUM_THREADS=1``: the nodes are single-threaded numerics (BLAS worker threads of 7
  processes would spin on 2 cores).

Use :func:`ros_env` to get the environment for child processes, or the context manager
:func:`ros_environment` to apply it to this process (it must be active before ``rclpy.init``).

**On a real robot network**, set the variables yourself before launching, e.g.::

    export ROS_DOMAIN_ID=7 ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
    wpg demo ...

A variable already set in the environment wins (unless ``force=True``, which tests use). When you
choose a discovery range other than ``LOCALHOST``, the localhost-only Fast DDS profile is not
installed either; point ``FASTRTPS_DEFAULT_PROFILES_FILE`` at your own profile if you need one.
"""

from __future__ import annotations

import contextlib
import os
import socket
from collections.abc import Iterator, Mapping

from wpg_core.paths import PARAMS_DIR

FASTDDS_PROFILE = PARAMS_DIR / "fastdds_localhost.xml"

#: Usable ROS domain ids: 0..101 avoid the Linux ephemeral port range; 0 is everybody's
#: default, so our own runs use 1..101.
DOMAIN_MIN, DOMAIN_MAX = 1, 101

ISOLATION_VARIABLES = (
    "ROS_DOMAIN_ID",
    "ROS_AUTOMATIC_DISCOVERY_RANGE",
    "RMW_IMPLEMENTATION",
    "FASTRTPS_DEFAULT_PROFILES_FILE",
    "FASTDDS_DEFAULT_PROFILES_FILE",
)


def _discovery_port(domain_id: int, participant: int = 0) -> int:
    """RTPS metatraffic unicast port of a participant:
    PB 7400 + DG 250 * domain + d1 10 + PG 2 * p."""
    return 7400 + 250 * domain_id + 10 + 2 * participant


def domain_in_use(domain_id: int) -> bool:
    """True if a DDS participant on this machine already holds ``domain_id``'s first port."""
    port = _discovery_port(domain_id)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return True
    return False


def pick_domain_id(seed: int | None = None) -> int:
    """A ROS domain id in 1..101 derived from ``seed`` (default: the pid), free on this machine.

    Starting from ``seed``, the first id whose first participant port is not bound is returned,
    so parallel test runs (different pids) land on different graphs. The check is a heuristic
    (another run may take the id a moment later); different starting points make clashes rare.
    """
    span = DOMAIN_MAX - DOMAIN_MIN + 1
    start = (os.getpid() if seed is None else seed) % span
    for k in range(span):
        candidate = DOMAIN_MIN + (start + k) % span
        if not domain_in_use(candidate):
            return candidate
    return DOMAIN_MIN + start


def ros_env(
    domain_id: int | None = None,
    *,
    base: Mapping[str, str] | None = None,
    force: bool = False,
    log_dir: str | os.PathLike | None = None,
) -> dict[str, str]:
    """The environment (a new dict) for wpg ROS processes.

    ``base`` defaults to ``os.environ``. Variables the user already set win unless ``force``;
    ``domain_id`` (if given) always wins. ``log_dir`` sets ``ROS_LOG_DIR`` (rcl's log files).
    """
    env = dict(os.environ if base is None else base)

    def put(key: str, value: str) -> None:
        if force or not env.get(key):
            env[key] = value

    if force:
        env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; conflicts with the range
    if domain_id is not None:
        if not 0 <= int(domain_id) <= 232:
            raise ValueError(f"ROS_DOMAIN_ID must be in 0..232, got {domain_id}")
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    else:
        put("ROS_DOMAIN_ID", str(pick_domain_id()))
    put("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    put("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    if env["ROS_AUTOMATIC_DISCOVERY_RANGE"].upper() == "LOCALHOST":
        put("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
        put("FASTDDS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    # every node is one thread of numerics; OpenBLAS's worker threads (one per core) spin after
    # each product and burn CPU the other processes of the suite need
    put("OPENBLAS_NUM_THREADS", "1")
    if log_dir is not None:
        env["ROS_LOG_DIR"] = str(log_dir)
    return env


@contextlib.contextmanager
def ros_environment(
    domain_id: int | None = None, *, force: bool = False, log_dir: str | os.PathLike | None = None
) -> Iterator[dict[str, str]]:
    """Apply :func:`ros_env` to ``os.environ`` for the duration of the block, then restore it.

    Yields the applied environment (pass it to child processes). rcl and Fast DDS read these
    variables when a context/participant is created, so call ``rclpy.init`` inside the block.
    """
    env = ros_env(domain_id, force=force, log_dir=log_dir)
    keys = set(ISOLATION_VARIABLES) | {"ROS_LOCALHOST_ONLY", "ROS_LOG_DIR"}
    saved = {k: os.environ.get(k) for k in keys}
    try:
        for k in keys:
            if k in env:
                os.environ[k] = env[k]
            else:
                os.environ.pop(k, None)
        yield env
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def describe(env: Mapping[str, str]) -> str:
    """One line naming the isolation settings of ``env`` (for logs and error messages)."""
    return " ".join(f"{k}={env.get(k, '')}" for k in ISOLATION_VARIABLES[:3])
