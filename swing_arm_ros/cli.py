"""The ``swing-arm`` command: offline and live tools around the swing model.

Every error a user's input can cause ends the command with one line on stderr and exit
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from .bag_tools import add_export_parser, add_info_parser, add_play_parser
from .bag_writer import add_bag_format_arguments
from .benchmark import add_bench_parser
from .errors import SwingArmError
from .report import add_report_parser

#: The swing shipped with the package (the paper's Table 2).
PACKAGE_DATA = Path(__file__).resolve().parent.parent / 'data'


def default_swing_path() -> Path:
    """data/federer_forehand.csv from the source tree, or the installed share directory."""
    candidate = PACKAGE_DATA / 'federer_forehand.csv'
    if candidate.exists():
        return candidate
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('swing_arm_ros')) / 'data' / candidate.name
    except Exception:  # noqa: BLE001 - no ament index: report the source-tree path
        return candidate


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not value > 0 or value == float('inf'):
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text}')
    return value


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .arm_model import ArmModel, load_arm_model
    from .bag_writer import bag_format_options, timestamped_bag_path
    from .simulate import simulate
    from .summary import format_counts, format_swing
    from .swing_file import load_swing

    swing = load_swing(args.swing_csv or default_swing_path())
    for warning in swing.warnings:
        print(f'swing-arm: warning: {warning}', file=sys.stderr)
    arm = load_arm_model(args.arm) if args.arm else ArmModel()
    bag = args.bag or timestamped_bag_path(prefix='simulated')
    result = simulate(swing, bag, arm=arm, sample_period=args.sample_period,
                      bag_options=bag_format_options(args))
    lines = [f'swing: {swing.source} ({len(swing)} samples, {swing.duration:.4f} s)']
    lines += format_counts('messages written per topic:', result.counts)
    swing_out = result.swing
    lines += format_swing(swing_out.times, swing_out.point_motion, swing_out.metrics)
    lines.append(f'compute {result.compute_seconds * 1e3:.1f} ms, write '
                 f'{result.write_seconds * 1e3:.1f} ms')
    lines.append(f'bag: {result.bag_path}')
    print('\n'.join(lines))
    return 0


def _cmd_pipeline(args: argparse.Namespace) -> int:
    from .bag_writer import timestamped_bag_path
    from .pipeline import run_pipeline
    from .summary import format_swing

    swing_csv = args.swing_csv or default_swing_path()
    bag = args.bag or timestamped_bag_path()
    print(f'running {swing_csv} through trajectory_node -> kinematics_node -> metrics_node '
          f'(separate processes) at {args.playback_speed}x ...', flush=True)
    result = run_pipeline(swing_csv, bag, sample_period=args.sample_period,
                          playback_speed=args.playback_speed, executor=args.executor)
    topics = sorted(set(result.published) | set(result.recorded))
    width = max(len(t) for t in topics) if topics else 5
    lines = [f'  {"topic":<{width}}  published  recorded']
    lines += [f'  {t:<{width}}  {result.published.get(t, 0):>9d}  {result.recorded.get(t, 0):>8d}'
              for t in topics]
    print('\n'.join(['messages per topic:', *lines]))
    if result.recording is not None:
        rec = result.recording
        print('\n'.join(format_swing(rec.times, rec.point_motion, rec.metrics)))
    lost = sum(result.published.values()) - sum(result.recorded.get(t, 0)
                                                for t in result.published)
    print(f'wall time {result.wall_seconds:.2f} s; lost {lost} message(s)')
    print(f'bag: {bag}')
    for problem in result.problems:
        print(f'swing-arm: error: {problem}', file=sys.stderr)
    return 0 if result.ok else 1


def _cmd_recover(args: argparse.Namespace) -> int:
    from .split_bag import recover_bag

    result = recover_bag(args.bag)
    print(f'{result.path}: indexed {len(result.files)} closed file(s), '
          f'{result.message_count} messages')
    for name in result.unfinished_parts:
        print(f'  removed the unfinished part {name} (its messages were never written)')
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='swing-arm', description='Turn a recorded swing into a ROS 2 arm-state stream.')
    sub = parser.add_subparsers(dest='command', required=True)

    sim = sub.add_parser('simulate', help='sample a swing offline and write a rosbag2 bag',
                         description='Sample the spline of a swing file and write every '
                         'pipeline topic to a new rosbag2 bag (MCAP, version 9), no DDS.')
    sim.add_argument('swing_csv', nargs='?', type=Path,
                     help='swing file (default: the shipped forehand, data/federer_forehand.csv)')
    sim.add_argument('--bag', type=Path, help='new bag directory (default: bags/simulated_<time>)')
    sim.add_argument('--sample-period', type=_positive_float, default=0.0035, metavar='S',
                     help='seconds of swing time between samples (default 0.0035)')
    sim.add_argument('--arm', type=Path, metavar='ARM_YAML', help='arm parameters (YAML)')
    add_bag_format_arguments(sim)
    sim.set_defaults(func=_cmd_simulate)

    pipe = sub.add_parser('pipeline', help='run the live ROS 2 pipeline on a swing, recording a bag',
                          description='Start trajectory_node, kinematics_node and metrics_node '
                          'as separate processes, run one swing, record every topic to a new '
                          'bag and check nothing was lost.')
    pipe.add_argument('swing_csv', nargs='?', type=Path,
                      help='swing file (default: the shipped forehand)')
    pipe.add_argument('--bag', type=Path, help='new bag directory (default: bags/swing_<time>)')
    pipe.add_argument('--sample-period', type=_positive_float, default=0.0035, metavar='S',
                      help='seconds of swing time between samples (default 0.0035)')
    pipe.add_argument('--playback-speed', type=_positive_float, default=1.0, metavar='X',
                      help='swing seconds per wall second (default 1.0; 0.1 is 10x slower)')
    pipe.add_argument('--executor', choices=('single', 'events'), default='single',
                      help='rclpy executor of each node (default: SingleThreadedExecutor)')
    pipe.set_defaults(func=_cmd_pipeline)

    recover = sub.add_parser('recover', help='make a bag a killed recorder left readable',
                             description='Write metadata.yaml for a bag whose recorder was '
                             'killed, from its closed files (like ros2 bag reindex).')
    recover.add_argument('bag', type=Path, help='bag directory without metadata.yaml')
    recover.set_defaults(func=_cmd_recover)

    add_report_parser(sub)
    add_bench_parser(sub)
    add_play_parser(sub)
    add_info_parser(sub)
    add_export_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except SwingArmError as exc:
        print(f'swing-arm: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
