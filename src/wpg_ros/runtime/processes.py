"""Start wpg nodes as separate OS processes, wait for the graph, and always stop them.

    from wpg_ros.runtime.env import ros_environment
    from wpg_ros.runtime.processes import ProcessGroup

    with ros_environment() as env, ProcessGroup(env) as procs:
        procs.start_node("wpg_ros.hal.nao_hal", params={"mode": "lockstep"})
        procs.wait_for_nodes(["/nao_hal"], timeout=10)
        ...                       # every process is stopped when the block ends,
                                  # on success, on an exception and on Ctrl-C

Each child runs in its own session (process group), so a terminal's Ctrl-C reaches only the
launcher, which then stops the children in reverse start order: SIGINT (rclpy's clean
shutdown), then SIGTERM, then SIGKILL, each after a timeout, to the whole group (grandchildren
included). On Linux a child also gets SIGTERM if the launcher dies without cleaning up
(``PR_SET_PDEATHSIG``, set between fork and exec; a child whose launcher died before that
terminates itself), and a wpg node stops promptly on SIGTERM even when idle
(:func:`wpg_ros.runtime.node_base.run_node`): after ``kill -9`` of the launcher every node is
gone within a second and the recorder has finished its file. :meth:`ProcessGroup.stop_all`
cannot be cut short by an exception (a launcher's Ctrl-C): it stops every process, then
re-raises. The output of each child (stdout and stderr, merged) is kept: the last
lines go into error messages, everything into ``log_dir/<name>.log`` if a ``log_dir`` is given.
"""

from __future__ import annotations

import atexit
import collections
import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

TAIL_LINES = 40


class ProcessError(RuntimeError):
    """A child process that failed to start, died, or a graph that did not come up."""


PR_SET_PDEATHSIG = 1


def _pdeathsig(parent: int):
    """The ``preexec_fn`` of a child of ``parent``: SIGTERM when the parent dies."""

    def set_pdeathsig() -> None:  # runs in the child between fork and exec
        try:
            libc = ctypes.CDLL("libc.so.6", use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
        except Exception:
            return
        if os.getppid() != parent:  # the launcher died before prctl: nobody will stop us
            os.kill(os.getpid(), signal.SIGTERM)

    return set_pdeathsig


class ManagedProcess:
    """One child process and the tail of its output."""

    def __init__(
        self,
        name: str,
        argv: Sequence[str],
        env: Mapping[str, str] | None,
        cwd: str | os.PathLike | None = None,
        log_path: Path | None = None,
    ):
        self.name = name
        self.argv = list(argv)
        self.tail: collections.deque[str] = collections.deque(maxlen=TAIL_LINES)
        self._log = open(log_path, "w", encoding="utf-8") if log_path else None
        preexec = _pdeathsig(os.getpid()) if sys.platform.startswith("linux") else None
        try:
            self.popen = subprocess.Popen(
                self.argv,
                env=dict(env) if env is not None else None,
                cwd=cwd,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                start_new_session=True,
                preexec_fn=preexec,
            )
        except OSError as exc:
            if self._log:
                self._log.close()
            raise ProcessError(f"cannot start {name} ({' '.join(self.argv)}): {exc}") from None
        self.pid = self.popen.pid
        self._reader = threading.Thread(target=self._read, name=f"{name}-output", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.popen.stdout is not None
        for raw in iter(self.popen.stdout.readline, b""):
            line = raw.decode("utf-8", "replace").rstrip("\n")
            self.tail.append(line)
            if self._log:
                self._log.write(line + "\n")
                self._log.flush()
        self.popen.stdout.close()

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def alive(self) -> bool:
        return self.popen.poll() is None

    def output_tail(self, lines: int = TAIL_LINES) -> str:
        if not self.alive():  # let the reader drain what the process wrote last
            self._reader.join(timeout=0.5)
        return "\n".join(list(self.tail)[-lines:])

    def describe_exit(self) -> str:
        code = self.returncode
        how = f"signal {-code}" if code is not None and code < 0 else f"status {code}"
        tail = self.output_tail()
        return f"{self.name} (pid {self.pid}) exited with {how}" + (
            f"; last output:\n{tail}" if tail else " (no output)"
        )

    def _signal_group(self, sig: int) -> None:
        try:
            os.killpg(self.pid, sig)
        except ProcessLookupError:
            pass
        except PermissionError:  # group gone and pid reused: signal the child alone
            try:
                self.popen.send_signal(sig)
            except ProcessLookupError:
                pass

    def stop(self, sigint_timeout: float = 5.0, sigterm_timeout: float = 3.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL to the process group; return the exit status."""
        for sig, timeout in (
            (signal.SIGINT, sigint_timeout),
            (signal.SIGTERM, sigterm_timeout),
            (signal.SIGKILL, 5.0),
        ):
            if not self.alive():
                break
            self._signal_group(sig)
            try:
                self.popen.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                continue
        # whatever is left in the group (grandchildren that outlived the leader)
        self._signal_group(signal.SIGKILL)
        code = self.popen.wait()
        self._reader.join(timeout=1.0)
        if self._log and not self._log.closed:
            self._log.close()
        return code


class ProcessGroup:
    """The set of child processes of one launcher run (a context manager)."""

    def __init__(
        self,
        env: Mapping[str, str] | None = None,
        *,
        log_dir: str | os.PathLike | None = None,
        cwd: str | os.PathLike | None = None,
        sigint_timeout: float = 5.0,
        sigterm_timeout: float = 3.0,
    ):
        self.env = dict(os.environ if env is None else env)
        self.log_dir = Path(log_dir) if log_dir is not None else None
        self.cwd = cwd
        self.sigint_timeout = sigint_timeout
        self.sigterm_timeout = sigterm_timeout
        self.processes: list[ManagedProcess] = []
        self._old_sigterm = None
        atexit.register(self.stop_all)

    # ------------------------------------------------------------------ starting
    def start(
        self, name: str, argv: Sequence[str], env: Mapping[str, str] | None = None
    ) -> ManagedProcess:
        """Start ``argv`` as child ``name`` (env: the group's, updated with ``env``)."""
        if any(p.name == name for p in self.processes):
            raise ProcessError(f"a process named {name!r} was already started")
        full_env = dict(self.env)
        if env:
            full_env.update(env)
        log_path = None
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            log_path = self.log_dir / f"{name}.log"
        proc = ManagedProcess(name, argv, full_env, self.cwd, log_path)
        self.processes.append(proc)
        return proc

    def start_node(
        self,
        module: str,
        *,
        name: str | None = None,
        params: Mapping[str, object] | None = None,
        params_file: str | os.PathLike | None = None,
        remaps: Mapping[str, str] | None = None,
        args: Sequence[str] = (),
        env: Mapping[str, str] | None = None,
    ) -> ManagedProcess:
        """``python -m <module> <args> --ros-args [-r __node:=name] [--params-file F]
        [-p k:=v]``."""
        # (through runtime.boot: a stop while the node imports exits quietly)
        argv = [sys.executable, "-m", "wpg_ros.runtime.boot", module, *args, "--ros-args"]
        if name is not None:
            argv += ["-r", f"__node:={name}"]
        for src, dst in (remaps or {}).items():
            argv += ["-r", f"{src}:={dst}"]
        if params_file is not None:
            argv += ["--params-file", str(params_file)]
        for key, value in (params or {}).items():
            argv += ["-p", f"{key}:={_param_text(value)}"]
        return self.start(name or module.rsplit(".", 1)[-1], argv, env)

    # ------------------------------------------------------------------ checking
    def check(self) -> None:
        """Raise :class:`ProcessError` if a child has exited."""
        for p in self.processes:
            if not p.alive():
                raise ProcessError(p.describe_exit())

    def wait_for(self, predicate, timeout: float, what: str, spin=None, poll: float = 0.05):
        """Wait until ``predicate()`` is true, checking that every child is alive meanwhile."""
        deadline = time.monotonic() + timeout
        while True:
            self.check()
            if predicate():
                return
            if time.monotonic() > deadline:
                tails = "\n".join(f"--- {p.name}:\n{p.output_tail(10)}" for p in self.processes)
                raise ProcessError(f"timed out after {timeout:.1f} s waiting for {what}\n{tails}")
            if spin is not None:
                spin(poll)
            else:
                time.sleep(poll)

    def wait_for_nodes(self, names: Iterable[str], timeout: float = 15.0, node=None) -> None:
        """Wait until every node in ``names`` (``/ns/name`` or ``name``) is on the ROS graph.

        ``node``: an rclpy node of this process to look with; by default a temporary probe node
        is made in its own rclpy context (the process environment must be the group's, e.g.
        inside ``ros_environment()``).
        """
        wanted = {n if n.startswith("/") else "/" + n for n in names}
        if node is not None:
            self._wait_nodes_with(node, wanted, timeout)
            return
        import rclpy
        from rclpy.context import Context

        ctx = Context()
        rclpy.init(context=ctx, domain_id=int(self.env["ROS_DOMAIN_ID"]))
        try:
            probe = rclpy.create_node(
                f"wpg_probe_{os.getpid()}", context=ctx, start_parameter_services=False
            )
            try:
                self._wait_nodes_with(probe, wanted, timeout)
            finally:
                probe.destroy_node()
        finally:
            ctx.try_shutdown()

    def _wait_nodes_with(self, node, wanted: set[str], timeout: float) -> None:
        def present() -> bool:
            have = {(ns.rstrip("/") + "/" + n) for n, ns in node.get_node_names_and_namespaces()}
            return wanted <= have

        self.wait_for(present, timeout, f"nodes {', '.join(sorted(wanted))}")

    # ------------------------------------------------------------------ stopping
    def stop_all(self) -> dict[str, int]:
        """Stop every started process (reverse order); return ``{name: exit status}``.
        An exception while one stops (a launcher's Ctrl-C) does not leave the others running:
        each is stopped, then the first exception is raised."""
        codes = {}
        pending: BaseException | None = None
        for p in reversed(self.processes):
            try:
                codes[p.name] = p.stop(self.sigint_timeout, self.sigterm_timeout)
            except BaseException as exc:
                pending = pending or exc
                try:
                    codes[p.name] = p.stop(self.sigint_timeout, self.sigterm_timeout)
                except BaseException:
                    pass
        if pending is not None:
            raise pending
        return codes

    def __enter__(self) -> ProcessGroup:
        # SIGTERM -> SystemExit (so the block's exit stops the children), unless the launcher
        # has a SIGTERM handler of its own (wpg demo: launch.LauncherSignals)
        if (
            threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
        ):

            def on_sigterm(signum, frame):
                raise SystemExit(128 + signum)

            self._old_sigterm = signal.signal(signal.SIGTERM, on_sigterm)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            self.stop_all()
        finally:
            if self._old_sigterm is not None:
                signal.signal(signal.SIGTERM, self._old_sigterm)
                self._old_sigterm = None
            atexit.unregister(self.stop_all)


def _param_text(value: object) -> str:
    """A Python value as ``--ros-args -p`` text (YAML): True -> true, [1, 2] -> [1, 2]."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_param_text(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return value if value else "''"
    return str(value)
