"""Start the node suite: every node as its own process (wpg demo), or all in one process (tests).

Node graph (topics in ../README, "Node suite")::

    /goal_pose, /wpg/footstep_goals ─► footstep_planner ─► /wpg/footsteps ─┐
    /joint_states (tick) ─────────────────────────────────────────────────► preview_controller
        ─► /wpg/stage1/tasks ─► head_tracker ─► /wpg/gaze/target ─┐  (/landmark ─► head_tracker)
        ─► /wpg/stage1/tasks ─► pik_stage1 ◄──────────────────────┘
               ─► /wpg/stage1/{joint_positions,base_pose} ─► zmp_estimator ─► /wpg/zmp/real_stage1
                                                                 ─► preview_controller (stage 2)
        ─► /wpg/stage2/tasks ─► pik_stage2 ─► /joint_commands, /wpg/base_pose ─► nao_hal
                                                        └─► zmp_estimator ─► /wpg/zmp/real
    nao_hal ─► /joint_states, /clock (lock-step: tick k+1 after the command of tick k)
"""

from __future__ import annotations

from collections.abc import Mapping

from wpg_msgs_py.pipeline import NODES_PARAMS

#: node name -> (module, extra argv)
NODES: dict[str, tuple[str, tuple[str, ...]]] = {
    "nao_hal": ("wpg_ros.hal.nao_hal", ()),
    "footstep_planner": ("wpg_ros.nodes.footstep_planner", ()),
    "head_tracker": ("wpg_ros.nodes.head_tracker", ()),
    "zmp_estimator": ("wpg_ros.nodes.zmp_estimator", ()),
    "pik_stage1": ("wpg_ros.nodes.pik_solver", ("--stage", "1")),
    "pik_stage2": ("wpg_ros.nodes.pik_solver", ("--stage", "2")),
    "preview_controller": ("wpg_ros.nodes.preview_controller", ()),
}
SUITE = tuple(NODES)


def node_factory(name: str, params_file=None, **kwargs):
    """A callable building node ``name`` (for run_node or an in-process executor)."""
    params_file = params_file or NODES_PARAMS
    if name == "nao_hal":
        from wpg_ros.hal.nao_hal import NaoHal
        return lambda: NaoHal(**kwargs) if params_file == NODES_PARAMS else NaoHal(params_file,
                                                                                  **kwargs)
    if name in ("pik_stage1", "pik_stage2"):
        from wpg_ros.nodes.pik_solver import PikSolverNode
        return lambda: PikSolverNode(int(name[-1]), params_file, **kwargs)
    module = {"footstep_planner": ("footstep_planner", "FootstepPlannerNode"),
              "head_tracker": ("head_tracker", "HeadTrackerNode"),
              "zmp_estimator": ("zmp_estimator", "ZmpEstimatorNode"),
              "preview_controller": ("preview_controller", "PreviewControllerNode")}.get(name)
    if module is None:
        raise KeyError(f"unknown node {name!r}; nodes: {', '.join(SUITE)}")
    import importlib

    cls = getattr(importlib.import_module(f"wpg_ros.nodes.{module[0]}"), module[1])
    return lambda: cls(params_file, **kwargs)


def realtime_overrides(params_file=None) -> dict[str, dict]:
    """The ``-p`` overrides of each node in real time (``wpg_demo.realtime`` of the nodes
    YAML: SCHED_FIFO priorities, the preview controller's start delay)."""
    from wpg_ros.runtime.node_base import load_params_section

    out: dict[str, dict] = {}
    for key, value in load_params_section(params_file or NODES_PARAMS, "wpg_demo").items():
        head, _, rest = key.partition(".")
        if head == "realtime" and "." in rest:
            node, _, param = rest.partition(".")
            out.setdefault(node, {})[param] = value
    return out


def start_suite(procs, *, params_file=None, hal_params: Mapping | None = None,
                node_params: Mapping[str, Mapping] | None = None, skip=(),
                realtime: bool = False) -> list[str]:
    """Start every node of the suite in ``procs`` (a ProcessGroup), each its own process;
    ``params_file``: a nodes YAML passed as ``--params-file`` (overrides params/nodes.yaml);
    ``hal_params``/``node_params``: ``-p`` overrides; ``realtime``: each node also gets
    :func:`realtime_overrides` (under those). Returns the node names."""
    names = []
    extra = realtime_overrides(params_file) if realtime else {}
    for name, (module, argv) in NODES.items():
        if name in skip:
            continue
        params = dict(extra.get(name, {}))
        params.update((node_params or {}).get(name, {}))
        if name == "nao_hal":
            params = {**(hal_params or {}), **params}
        pf = params_file if name != "nao_hal" else None
        procs.start_node(module, name=name, params=params, params_file=pf, args=list(argv))
        names.append(name)
    return names
