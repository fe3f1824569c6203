"""``wpg demo --backend mujoco``'s check (wpg_ros.cli.demo._cmd_demo), in-process: MuJoCo is a
runtime dependency, so the backend builds and the demo goes on to the launcher with it; a backend
that cannot be built is a one-line error (status 2) before anything starts. The launcher is
replaced by a stub: no process is started here (the walks are test/suite/)."""

import pytest

from wpg_ros.cli.main import main as wpg


@pytest.fixture
def launches(monkeypatch):
    """Stub wpg_ros.runtime.launch.run_suite (demo imports it when it runs): record the call
    and stop there with a DemoError, so nothing starts."""
    import wpg_ros.runtime.launch as launch

    calls = []

    def run_suite(out, **kwargs):
        calls.append(kwargs)
        raise launch.DemoError("stub launcher: not started")

    monkeypatch.setattr(launch, "run_suite", run_suite)
    return calls


def test_demo_accepts_the_mujoco_backend(tmp_path, launches, capsys):
    from wpg_ros.hal.backends import BACKENDS, MujocoBackend

    assert isinstance(BACKENDS["mujoco"](), MujocoBackend)  # builds without arguments
    status = wpg(["demo", "--backend", "mujoco", "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err
    assert "--backend" not in err, err  # the backend check passed
    assert status == 1 and "stub launcher" in err  # ... and the launcher was called
    assert len(launches) == 1 and launches[0]["hal_params"]["backend"] == "mujoco"


def test_demo_refuses_an_unavailable_backend_in_one_line(tmp_path, launches, monkeypatch, capsys):
    from wpg_ros.hal import backends

    def unavailable(*args, **kwargs):
        raise backends.BackendError("backend 'mujoco' needs the mujoco package: (test)")

    monkeypatch.setitem(backends.BACKENDS, "mujoco", unavailable)
    out = tmp_path / "m"
    status = wpg(["demo", "--backend", "mujoco", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert err.count("\n") == 0 and err.startswith("wpg: error: --backend mujoco"), err
    assert "not available" in err
    assert launches == [] and not out.exists()
