"""Write docs/foxglove/wpg_layout.json, the Foxglove layout of a wpg run (a run.mcap, sim.mcap, or
`wpg demo --foxglove` live), with foxglove-sdk's layout types (foxglove.layouts):

* a 3D panel: the robot (URDF from /robot_description, moved by /tf), the plan's markers
  (footsteps, landmark, obstacles) and the sample markers (ZMPs, CoM, support polygon, gaze ray);
* plots of ZMP x and y (reference, preview, real, measured) with the CoM (reference, corrected);
* the joint angles (/joint_commands, the 22 joints of docs/interfaces.md section 2).

    .venv/bin/python scripts/foxglove_layout.py
"""

from __future__ import annotations

from pathlib import Path

import foxglove.layouts as fl

from wpg_core.joints import JOINT_NAMES

OUT = Path(__file__).resolve().parents[1] / "docs" / "foxglove" / "wpg_layout.json"
ZMP = {  # name -> colour (the plots' and markers' colours)
    "reference": "#333333",
    "preview": "#1f77b4",
    "real": "#2ca02c",
    "measured": "#d62728",
}
COM = {"reference": "#ff7f0e", "corrected": "#9467bd"}


def _axis_plot(axis: str) -> fl.PlotPanel:
    series = [
        fl.PlotSeries(value=f"/wpg/zmp/{n}.point.{axis}", label=f"ZMP {n}", color=c)
        for n, c in ZMP.items()
    ] + [
        fl.PlotSeries(
            value=f"/wpg/com/{n}.point.{axis}", label=f"CoM {n}", color=c, line_style="dashed"
        )
        for n, c in COM.items()
    ]
    return fl.PlotPanel(
        title=f"ZMP and CoM, {axis} (m)",
        config=fl.PlotConfig(paths=series, show_legend=True, legend_display="top"),
    )


def layout() -> fl.Layout:
    three_d = fl.ThreeDeePanel(
        title="NAO, footsteps, ZMP",
        config=fl.ThreeDeeConfig(
            follow_tf="base",
            fixed_frame="world",
            follow_mode="follow-position",
            camera_state=fl.ThreeDeeCameraState(
                distance=1.6, phi=60.0, theta_offset=35.0, perspective=True
            ),
            layers={
                "grid": fl.BaseRendererGridLayerSettings(),
                "nao": fl.BaseRendererUrdfLayerSettings(
                    label="NAO (/robot_description)",
                    source_type="topic",
                    topic="/robot_description",
                    display_mode="visual",
                ),
            },
            topics={
                "/wpg/markers/plan": fl.BaseRendererRosMarkerTopicSettings(visible=True),
                "/wpg/markers": fl.BaseRendererRosMarkerTopicSettings(visible=True),
            },
        ),
    )
    joints = fl.PlotPanel(
        title="joint angles, /joint_commands (rad)",
        config=fl.PlotConfig(
            paths=[
                fl.PlotSeries(value=f"/joint_commands.position[{i}]", label=name)
                for i, name in enumerate(JOINT_NAMES)
            ],
            show_legend=True,
            legend_display="left",
        ),
    )
    plots = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(content=_axis_plot("x")),
            fl.SplitItem(content=_axis_plot("y")),
            fl.SplitItem(content=joints),
        ],
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[
                fl.SplitItem(proportion=3, content=three_d),
                fl.SplitItem(proportion=2, content=plots),
            ],
        )
    )


def main() -> int:
    import json

    text = json.dumps(json.loads(layout().to_json()), indent=1) + "\n"
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(text)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
