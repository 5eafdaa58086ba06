"""The shipped Foxglove layout ``foxglove/swing_arm.json``, built with foxglove-sdk's layouts.

A 3-D panel in frame ``world`` (the URDF from /robot_description, moved by /tf; the markers
and /arm/poses' axes), beside three plots: the racket centre's, wrist's and elbow's speeds
(/arm/point_motion), the stress of eq. 7 with each weight set (/swing/metrics) and the six
joint angles (/joint_states). Plots address a named scalar by its index in ``position``;
the labels are the names, from the same tables the nodes publish. Regenerate the file with
``python -m swing_arm_ros.apps.foxglove_layout foxglove/swing_arm.json`` (a test keeps the
shipped file equal to this).
"""

from __future__ import annotations

import json
import sys

from ..messages import topics
from ..model.arm.arm_model import ArmModel
from ..model.arm.kinematics import JOINT_NAMES
from ..model.costs.metrics import metric_names
from ..model.sampled_swing import POINT_MOTION_NAMES

SPEEDS = ('racket_centre_speed', 'wrist_speed', 'elbow_speed')
STRESSES = ('stress_segmental_mass', 'stress_accumulated_mass', 'stress_segment_length')


def _series(fl, topic: str, names: tuple[str, ...], chosen: tuple[str, ...]) -> list:
    """Plot series of named scalars: ``topic.position[i]`` labelled with the i-th name."""
    return [fl.PlotSeries(value=f'{topic}.position[{names.index(name)}]', label=name,
                          enabled=True, timestamp_method='headerStamp')
            for name in chosen]


def _plot(fl, title: str, series: list, unit: str):
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=series, show_legend=True, legend_display='top', y_axis_label=unit,
        x_axis_val='timestamp'))


def build_layout():
    """The layout as foxglove-sdk's :class:`foxglove.layouts.Layout`."""
    import foxglove.layouts as fl

    three_d = fl.ThreeDeePanel(title='swing arm (world)', config=fl.ThreeDeeConfig(
        follow_tf=topics.WORLD_FRAME,
        layers={
            'grid': fl.BaseRendererGridLayerSettings(visible=True, label='ground'),
            'urdf': fl.BaseRendererUrdfLayerSettings(
                visible=True, label='swing_arm URDF', source_type='topic',
                topic=topics.ROBOT_DESCRIPTION, control_mode='transforms'),
        },
        topics={
            topics.MARKERS: fl.BaseRendererRosMarkerTopicSettings(visible=True),
            topics.POSES: fl.BaseRendererPosesTopicSettings(visible=True, type='axis',
                                                            axis_scale=0.5),
        }))
    speeds = _plot(fl, 'speed (m/s)', _series(fl, topics.POINT_MOTION, POINT_MOTION_NAMES,
                                              SPEEDS), 'm/s')
    stresses = _plot(fl, 'stress, eq. 7 (weight x rad)', _series(
        fl, topics.METRICS, metric_names(ArmModel()), STRESSES), 'weight x rad')
    joints = _plot(fl, 'joint angles (rad)', _series(fl, topics.JOINT_STATES, JOINT_NAMES,
                                                     JOINT_NAMES), 'rad')
    plots = fl.SplitContainer(direction='column', items=[
        fl.SplitItem(content=speeds), fl.SplitItem(content=stresses),
        fl.SplitItem(content=joints)])
    return fl.Layout(content=fl.SplitContainer(direction='row', items=[
        fl.SplitItem(proportion=3, content=three_d), fl.SplitItem(proportion=2,
                                                                  content=plots)]))


def layout_json() -> str:
    """The layout file's text: the SDK's JSON, indented, ending in a newline."""
    return json.dumps(json.loads(build_layout().to_json()), indent=2) + '\n'


if __name__ == '__main__':
    from .urdf_command import write_text_file
    write_text_file(sys.argv[1], layout_json())
