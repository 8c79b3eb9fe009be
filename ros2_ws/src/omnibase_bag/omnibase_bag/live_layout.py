"""The Foxglove layout of the live view, built with the SDK's layout types (``foxglove.layouts``).

``python -m omnibase_bag.live_layout FILE`` writes it; the repository keeps the result in
``ros2_ws/src/omnibase_bag/docs/live_view_layout.json`` (Foxglove: Layouts > Import from file),
and a test checks that the file is this module's output and that the live view advertises
every topic it names.  On the left the 3D view in ``odom`` following ``base_link``, with the URDF
from ``robot_description`` posed by /tf, and the path in the plane; on the right, plots of the
commanded against the measured chassis velocity, H with the supplied energy, V, the rolling
forces lambda and the wheel torques.
"""
from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import foxglove.layouts as fl

from omnibase_ros.contract import (CHASSIS_FRAME, CONTROLLER_STATE_TOPIC, ENERGY_TOPIC, FIXED_FRAME, ODOM_TOPIC,
                                   ROBOT_DESCRIPTION_TOPIC, ROLLING_FORCES_TOPIC, WHEEL_TORQUE_CMD_TOPIC)

__all__ = ['layout', 'layout_json', 'layout_topics', 'main']

_TOPIC = re.compile(r'^(/[A-Za-z0-9_/]*?[A-Za-z0-9_])(?:\.|$)')


def _plot(title: str, series: list[tuple[str, str]], y_label: str) -> fl.PlotPanel:
    """A plot against the messages' header stamps of (message path, label) series."""
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=value, label=label, timestamp_method='headerStamp') for value, label in series],
        y_axis_label=y_label, show_legend=True, legend_display='top'))


def layout(frame_prefix: str = '', namespace: str = '') -> fl.Layout:
    """The layout for a base whose frames carry ``frame_prefix`` and whose topics are in ``namespace``."""
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    three_d = fl.ThreeDeePanel(title='omnibase', config=fl.ThreeDeeConfig(
        fixed_frame=frame_prefix + FIXED_FRAME, follow_tf=frame_prefix + CHASSIS_FRAME, follow_mode='follow-position',
        layers={'grid': fl.BaseRendererGridLayerSettings(label='ground', frame_id=frame_prefix + FIXED_FRAME),
                'urdf': fl.BaseRendererUrdfLayerSettings(label='omnibase', source_type='topic',
                                                         topic=f'{ns}/{ROBOT_DESCRIPTION_TOPIC}', control_mode='transforms')},
        topics={f'{ns}/{ODOM_TOPIC}': fl.BaseRendererPoseTopicSettings(visible=True, type='arrow')}))
    path = fl.PlotPanel(title='path in odom (y against x, m)', config=fl.PlotConfig(
        x_axis_val='custom', x_axis_path=fl.PlotXAxisPath(value=f'{ns}/{ODOM_TOPIC}.pose.pose.position.x'),
        paths=[fl.PlotSeries(value=f'{ns}/{ODOM_TOPIC}.pose.pose.position.y', label='y (m)',
                             timestamp_method='receiveTime')],
        x_axis_label='x (m)', y_axis_label='y (m)'))
    velocity = _plot('chassis velocity: commanded (after limits) and measured', [
        (f'{ns}/{CONTROLLER_STATE_TOPIC}.command.linear.x', 'vx*'), (f'{ns}/{ODOM_TOPIC}.twist.twist.linear.x', 'vx'),
        (f'{ns}/{CONTROLLER_STATE_TOPIC}.command.linear.y', 'vy*'), (f'{ns}/{ODOM_TOPIC}.twist.twist.linear.y', 'vy'),
        (f'{ns}/{CONTROLLER_STATE_TOPIC}.command.angular.z', 'wz*'), (f'{ns}/{ODOM_TOPIC}.twist.twist.angular.z', 'wz')],
        'm/s, rad/s')
    energy = _plot('energy: H and the supplied energy', [
        (f'{ns}/{ENERGY_TOPIC}.hamiltonian', 'H'), (f'{ns}/{ENERGY_TOPIC}.supplied_energy', 'supplied'),
        (f'{ns}/{ENERGY_TOPIC}.dissipated_energy', 'dissipated')], 'J')
    lyapunov = _plot('Lyapunov function V', [(f'{ns}/{CONTROLLER_STATE_TOPIC}.lyapunov', 'V')], 'J')
    rolling = _plot('rolling forces lambda = r F_r', [
        (f'{ns}/{ROLLING_FORCES_TOPIC}.multiplier[{i}]', f'lambda_{i + 1}') for i in range(3)], 'N m')
    torques = _plot('wheel torques', [
        (f'{ns}/{WHEEL_TORQUE_CMD_TOPIC}.torque[{i}]', f'tau_{i + 1} command') for i in range(3)], 'N m')
    right = fl.SplitContainer(direction='column', items=[
        fl.SplitItem(content=panel) for panel in (velocity, energy, lyapunov, rolling, torques)])
    left = fl.SplitContainer(direction='column', items=[fl.SplitItem(proportion=2, content=three_d),
                                                        fl.SplitItem(content=path)])
    return fl.Layout(content=fl.SplitContainer(direction='row', items=[
        fl.SplitItem(proportion=3, content=left), fl.SplitItem(proportion=2, content=right)]))


def layout_json(frame_prefix: str = '', namespace: str = '') -> str:
    """The layout as the JSON text of the file (indented)."""
    return json.dumps(json.loads(layout(frame_prefix, namespace).to_json()), indent=2) + '\n'


def layout_topics(text: str) -> set[str]:
    """Every topic a layout's JSON text names (message paths ``/topic.field`` and topic settings)."""
    found: set[str] = set()

    def visit(node: object) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                if isinstance(key, str) and key.startswith('/'):
                    found.add(key)  # per-topic settings
                visit(value)
        elif isinstance(node, list):
            for value in node:
                visit(value)
        elif isinstance(node, str) and (match := _TOPIC.match(node)):
            found.add(match.group(1))

    visit(json.loads(text))
    return found


def main(args: list[str] | None = None) -> int:
    """Write the layout to a file."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('output', type=Path, help='layout file to write (.json)')
    parser.add_argument('--frame-prefix', default='', help="frame_prefix of the base's frames")
    parser.add_argument('--namespace', default='', help="namespace of the base's topics")
    options = parser.parse_args(args)
    options.output.write_text(layout_json(options.frame_prefix, options.namespace))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
