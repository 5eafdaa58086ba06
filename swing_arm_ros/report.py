"""``swing-arm report``: the paper's Figures 4-10 and a summary, from a swing file or a bag.

:func:`write_report` takes either a swing file (CSV, see :mod:`swing_arm_ros.swing_file`),
which it samples every 0.0035 s of swing time as ``swing-arm simulate`` does, or a rosbag2
bag directory that ``swing-arm simulate`` (or the live pipeline's recorder) wrote, which it
reads back from the topics (see :mod:`swing_arm_ros.topics`):

- ``/swing/joint_trajectory``: swing time (``time_from_start``), q, dq/dt, d2q/dt2;
- ``/arm/poses``: shoulder, elbow, wrist and racket centre;
- ``/arm/point_motion`` and ``/swing/metrics``: named scalars, looked up by name;
- ``/swing/knots`` (latched): the swing file's samples, the nodes of Figures 4-6.

Per-sample messages are joined on their shared header stamp. Only the first swing of a bag
is used: the samples up to the first time ``time_from_start`` stops increasing (a looping
live swing starts again at 0). Samples' ``time_from_start`` counts from the swing's first
sample and the knots' from the file's zero, so sample times are shifted by the first knot's
time: every time in a report is the swing file's time, whichever the source.

Files written into the output directory (created when missing; these names are replaced,
nothing else there is touched), every PNG 800 x 500 pixels (8 x 5 in at 100 dpi):

===================================  ========================================================
fig4_polynomial_vs_spline_q1.png     q1: degree-10 least-squares polynomial vs the spline,
                                     with the nodes (degrees)
fig5_splines_q1_q3.png               q1..q3 splines with their nodes (degrees)
fig6_splines_q4_q6.png               q4..q6 splines with their nodes (degrees)
fig7_swing_3d.png                    the 3-D swing in cm (world frame, z up, ground at 0):
                                     the arm at every sample, paths of elbow, wrist, racket
fig8_speed_acceleration.png          speed (m/s) and acceleration (m/s^2) of elbow, wrist,
                                     racket centre, with the impact window shaded
fig9_stress.png                      eq. 7: per-joint terms w_i |q_i - q_i^N| with
                                     segmental-mass weights, and the total per weight set,
                                     in weight x degrees as the paper plots them
fig10_potential_energy.png           eq. 8 (J) and eq. 9's step change (J^2)
summary.json, summary.md             the key numbers (see :func:`summarize`)
===================================  ========================================================

The **impact window** is our estimate, not the paper's: the contiguous interval around the
racket centre's peak speed where its speed, linearly interpolated between samples, is at
least :data:`IMPACT_SPEED_FRACTION` (90 %) of that peak.

Figures are drawn with matplotlib's object-oriented API on Agg canvases (no pyplot, so no
global backend is switched and nothing needs a display) and written as 256-colour palette
PNGs with Pillow (a requirement of matplotlib): line plots look the same at a third of the
bytes. matplotlib and tqdm are imported only when a report is made, so registering the
subcommand costs nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from .errors import BagError, SwingArmError

#: Seconds of swing time between samples of a swing file (the paper's 100 marks / 0.35 s).
SAMPLE_PERIOD = 0.0035
#: Every figure's size in inches and resolution: 800 x 500 pixels.
FIGURE_SIZE_IN = (8.0, 5.0)
FIGURE_DPI = 100
#: Impact window: where the racket centre's speed is at least this fraction of its peak.
IMPACT_SPEED_FRACTION = 0.9
#: Figure 4's polynomial degree and joint (index into q1..q6).
POLYNOMIAL_DEGREE = 10
POLYNOMIAL_JOINT = 0
#: The weight set of Figure 9's per-joint terms (the first set of the arm if it has none such).
JOINT_STRESS_WEIGHT_SET = 'segmental_mass'
#: Units of the default weight sets, for axis labels and the summary (others: "weight").
WEIGHT_SET_UNITS = {'segmental_mass': 'kg', 'accumulated_mass': 'kg', 'segment_length': 'cm'}

SUMMARY_JSON = 'summary.json'
SUMMARY_MD = 'summary.md'

_POINT_LABELS = {'shoulder': 'shoulder', 'elbow': 'elbow', 'wrist': 'wrist',
                 'racket_centre': 'racket centre'}
_MOVING_POINTS = ('elbow', 'wrist', 'racket_centre')
_POINT_COLOURS = {'shoulder': 'black', 'elbow': 'tab:blue', 'wrist': 'tab:green',
                  'racket_centre': 'tab:red'}
_POINT_STYLES = {'elbow': '-', 'wrist': '--', 'racket_centre': ':'}


class ReportError(SwingArmError):
    """A report that cannot be written (output directory or file not writable)."""


@dataclass(frozen=True)
class SwingSeries:
    """One swing as the report needs it, whether computed from a file or read from a bag.

    ``times`` (N,) swing time in s; ``positions``, ``velocities``, ``accelerations`` (N, 6)
    in rad, rad/s, rad/s^2; ``points`` (N, 4, 3) shoulder, elbow, wrist, racket centre in m
    (world frame, z up); ``motion`` (N, M) named by ``motion_names`` (``elbow_speed`` ...);
    ``metrics`` (N, K) named by ``metric_names`` (``stress_segmental_mass`` ...);
    ``knot_times`` (S,) and ``knot_angles`` (S, 6) rad: the swing file's samples.
    """

    source: str
    kind: str  # 'swing_csv' or 'bag'
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    points: np.ndarray
    motion_names: tuple[str, ...]
    motion: np.ndarray
    metric_names: tuple[str, ...]
    metrics: np.ndarray
    knot_times: np.ndarray
    knot_angles: np.ndarray

    def motion_of(self, name: str) -> np.ndarray:
        """One /arm/point_motion value over the swing, e.g. ``racket_centre_speed``."""
        return self.motion[:, self.motion_names.index(name)]

    def metric(self, name: str) -> np.ndarray:
        """One /swing/metrics value over the swing, e.g. ``potential_energy``."""
        return self.metrics[:, self.metric_names.index(name)]

    @property
    def stress_sets(self) -> tuple[str, ...]:
        """Names of the weight sets whose total stress (eq. 7) the swing carries."""
        return tuple(n[len('stress_'):] for n in self.metric_names if n.startswith('stress_'))


@dataclass(frozen=True)
class FigureData:
    """What one figure plots: ``lines`` maps ``'<axes>/<line label>'`` to the line's data,
    (n, 2) x, y or (n, 3) x, y, z in the plotted units, read back from the drawn figure's
    lines (see :func:`figure_lines`)."""

    file: Path
    title: str
    lines: Mapping[str, np.ndarray]
    size_px: tuple[int, int]


@dataclass(frozen=True)
class Report:
    """What :func:`write_report` wrote: every file, the summary, and each figure's data."""

    out_dir: Path
    files: tuple[Path, ...]
    summary: dict[str, Any]
    figures: Mapping[str, FigureData]  # by file name, e.g. 'fig8_speed_acceleration.png'


# --------------------------------------------------------------------------- loading


def swing_series(swing: Any, arm: Any, *, sample_period: float = SAMPLE_PERIOD,
                 source: str | None = None) -> SwingSeries:
    """Sample a :class:`~swing_arm_ros.swing_file.SwingData` as ``swing-arm simulate`` does."""
    from .sampled_swing import POINT_MOTION_NAMES, sample_swing
    from .trajectory import SplineTrajectory, sample_times

    trajectory = SplineTrajectory.from_swing(swing)
    times = sample_times(trajectory.start, trajectory.end, sample_period)
    sampled = sample_swing(trajectory, arm, times)
    return SwingSeries(
        source=source if source is not None else str(swing.source), kind='swing_csv',
        times=sampled.times, positions=sampled.joints.positions,
        velocities=sampled.joints.velocities, accelerations=sampled.joints.accelerations,
        points=sampled.kinematics.positions, motion_names=tuple(POINT_MOTION_NAMES),
        motion=sampled.point_motion, metric_names=tuple(sampled.metrics.names),
        metrics=sampled.metrics.values, knot_times=np.asarray(swing.times, dtype=float),
        knot_angles=swing.angles_rad)


def _seconds(duration: Any) -> float:
    return duration.sec + duration.nanosec * 1e-9


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def read_bag_series(path: Path | str) -> SwingSeries:
    """Rebuild a swing's arrays from a bag written by ``swing-arm simulate``.

    Raises:
        BagError: the path is missing or not a bag, the bag cannot be read or decoded, or it
            lacks a topic the report needs; the one-line message names the path.
    """
    from rosbags.rosbag2 import Reader

    from . import messages, topics

    path = Path(path)
    if path.is_file() and _names_bag_file(path):
        path = path.parent  # metadata.yaml or the storage file named instead of the bag
    if not path.exists():
        raise BagError(f'{path}: no such bag directory')
    if not path.is_dir():
        raise BagError(f'{path}: not a bag directory (a rosbag2 bag is a directory holding '
                       'metadata.yaml)')
    if not (path / 'metadata.yaml').is_file():
        raise BagError(f'{path}: not a rosbag2 bag (it has no metadata.yaml)')
    sample_topics = (topics.JOINT_TRAJECTORY, topics.POSES, topics.POINT_MOTION,
                     topics.METRICS)
    wanted = (*sample_topics, topics.KNOTS)
    by_stamp: dict[str, dict[int, Any]] = {topic: {} for topic in sample_topics}
    knots = None
    try:
        with Reader(path) as reader:
            connections = []
            for conn in reader.connections:
                if conn.topic not in wanted:
                    continue
                expected = topics.TOPIC_BY_NAME[conn.topic].msgtype
                if conn.msgtype != expected:
                    raise BagError(f'{path}: topic {conn.topic} has type {conn.msgtype}, '
                                   f'expected {expected}')
                connections.append(conn)
            for conn, _, raw in reader.messages(connections=connections):
                message = messages.decode(conn.topic, raw, conn.msgtype)
                if conn.topic == topics.KNOTS:
                    knots = message
                else:
                    by_stamp[conn.topic][messages.stamp_ns(message)] = message
    except BagError:
        raise
    except Exception as exc:  # noqa: BLE001 - rosbags and its storage raise many kinds
        raise BagError(f'{path}: cannot read the bag: {_first_line(exc)}') from None

    for topic in sample_topics:
        if not by_stamp[topic]:
            raise BagError(f'{path}: has no {topic} messages; expected a bag written by '
                           'swing-arm simulate')
    if knots is None or not knots.points:
        raise BagError(f'{path}: has no {topics.KNOTS} message (the swing file\'s samples)')
    stamps = sorted(set.intersection(*(set(by_stamp[t]) for t in sample_topics)))
    if len(stamps) < 2:
        raise BagError(f'{path}: fewer than two samples carry all of '
                       f'{", ".join(sample_topics)} with one header stamp')
    try:
        return _series_from_messages(path, stamps, by_stamp, knots)
    except (ValueError, IndexError) as exc:
        raise BagError(f'{path}: unusable messages: {_first_line(exc)}') from None


def _series_from_messages(path: Path, stamps: list[int], by_stamp: dict[str, dict[int, Any]],
                          knots: Any) -> SwingSeries:
    from . import messages, topics

    points = [by_stamp[topics.JOINT_TRAJECTORY][s].points for s in stamps]
    if any(len(p) != 1 for p in points):
        raise ValueError(f'{topics.JOINT_TRAJECTORY} messages must hold one point each')
    points = [p[0] for p in points]
    times = np.array([_seconds(p.time_from_start) for p in points])
    steps = np.flatnonzero(np.diff(times) <= 0)
    count = int(steps[0]) + 1 if steps.size else len(times)  # the first swing only
    if count < 2:
        raise ValueError('swing time does not increase between the first two samples')
    stamps, points, times = stamps[:count], points[:count], times[:count]

    def joint_array(attribute: str) -> np.ndarray:
        values = np.array([np.asarray(getattr(p, attribute), dtype=float) for p in points])
        if values.shape != (count, 6):
            raise ValueError(f'{topics.JOINT_TRAJECTORY} {attribute} must have six values')
        return values

    poses = np.array([messages.pose_positions(by_stamp[topics.POSES][s]) for s in stamps])
    if poses.shape != (count, 4, 3):
        raise ValueError(f'{topics.POSES} messages must hold four poses')

    def named(topic: str) -> tuple[tuple[str, ...], np.ndarray]:
        msgs = [by_stamp[topic][s] for s in stamps]
        names = tuple(msgs[0].name)
        if any(tuple(m.name) != names for m in msgs):
            raise ValueError(f'{topic} changes its names during the swing')
        values = np.array([np.asarray(m.position, dtype=float) for m in msgs])
        if values.shape != (count, len(names)):
            raise ValueError(f'{topic} needs one position per name')
        return names, values

    motion_names, motion = named(topics.POINT_MOTION)
    metric_names, metrics = named(topics.METRICS)
    needed = [f'{p}_{q}' for p in _MOVING_POINTS for q in ('speed', 'acceleration')]
    missing = [n for n in needed if n not in motion_names]
    missing += [n for n in ('potential_energy', 'potential_energy_change_step')
                if n not in metric_names]
    if missing or not any(n.startswith('stress_') for n in metric_names):
        raise ValueError(f'missing named values: {", ".join(missing) or "stress_*"}')
    knot_times = np.array([_seconds(p.time_from_start) for p in knots.points])
    knot_angles = np.array([np.asarray(p.positions, dtype=float) for p in knots.points])
    if knot_angles.shape != (len(knot_times), 6):
        raise ValueError(f'{topics.KNOTS} points must have six positions')
    # Samples count swing time from the swing's first sample, knots carry the file's times:
    # report both on the file's clock, as a report from the swing file does.
    times = times + knot_times[0]
    return SwingSeries(
        source=str(path), kind='bag', times=times, positions=joint_array('positions'),
        velocities=joint_array('velocities'), accelerations=joint_array('accelerations'),
        points=poses, motion_names=motion_names, motion=motion, metric_names=metric_names,
        metrics=metrics, knot_times=knot_times, knot_angles=knot_angles)


def _names_bag_file(path: Path) -> bool:
    """metadata.yaml or a storage file: a bag's own file, standing for its directory."""
    return path.name == 'metadata.yaml' or path.suffix.lower() in ('.mcap', '.db3')


def _is_bag_path(path: Path) -> bool:
    """A directory or a bag's own file; a missing path unless it is named like a swing file."""
    if path.is_dir() or _names_bag_file(path):
        return True
    if path.is_file():
        return False
    return path.suffix.lower() != '.csv'


def load_series(source: Path | str, arm: Any) -> SwingSeries:
    """A swing file (sampled with ``arm``) or a bag directory, as a :class:`SwingSeries`."""
    from .swing_file import load_swing

    source = Path(source)
    if _is_bag_path(source):
        return read_bag_series(source)
    return swing_series(load_swing(source), arm)


# --------------------------------------------------------------------------- summary


def impact_window(times: np.ndarray, speed: np.ndarray,
                  fraction: float = IMPACT_SPEED_FRACTION) -> tuple[float, float]:
    """(start, end) s of the contiguous span around the peak of ``speed`` where it is at least
    ``fraction`` of the peak, the ends linearly interpolated between samples."""
    times, speed = np.asarray(times, dtype=float), np.asarray(speed, dtype=float)
    peak = int(np.argmax(speed))
    threshold = fraction * speed[peak]

    def crossing(inside: int, outside: int) -> float:
        s0, s1 = speed[outside], speed[inside]
        share = (threshold - s0) / (s1 - s0) if s1 != s0 else 1.0
        return float(times[outside] + share * (times[inside] - times[outside]))

    first = peak
    while first > 0 and speed[first - 1] >= threshold:
        first -= 1
    last = peak
    while last < len(speed) - 1 and speed[last + 1] >= threshold:
        last += 1
    start = float(times[0]) if first == 0 else crossing(first, first - 1)
    end = float(times[-1]) if last == len(speed) - 1 else crossing(last, last + 1)
    return start, end


def polynomial_degree(series: SwingSeries) -> int:
    """Figure 4's degree, 10, or one less than the number of nodes of a shorter swing."""
    return min(POLYNOMIAL_DEGREE, len(series.knot_times) - 1)


def polynomial_node_misses(series: SwingSeries,
                           joint: int = POLYNOMIAL_JOINT) -> tuple[Any, np.ndarray]:
    """Figure 4's least-squares polynomial of one joint (radians) and its misses at the nodes
    (polynomial - node, degrees)."""
    from .trajectory import fit_polynomial

    fit = fit_polynomial(series.knot_times, series.knot_angles[:, joint],
                         polynomial_degree(series))
    misses = np.rad2deg(fit(series.knot_times) - series.knot_angles[:, joint])
    return fit, misses


def summarize(series: SwingSeries) -> dict[str, Any]:
    """The report's key numbers (plain floats; JSON-ready).

    Peak speed and acceleration of elbow, wrist and racket centre with their swing times; the
    impact window (see the module docstring); total stress (eq. 7) at the first and last
    sample per weight set, in weight x rad (SI, as /swing/metrics) and weight x deg (the
    paper's Figure 9); potential energy's (eq. 8) minimum and maximum and eq. 9's largest step
    change, with times; the degree-10 polynomial's largest miss of a q1 node (Figure 4).
    """
    t = series.times
    at = lambda i: float(t[int(i)])  # noqa: E731
    peaks: dict[str, Any] = {}
    for point in _MOVING_POINTS:
        speed = series.motion_of(f'{point}_speed')
        acceleration = series.motion_of(f'{point}_acceleration')
        peaks[point] = {
            'peak_speed_m_s': float(speed.max()), 'peak_speed_time_s': at(speed.argmax()),
            'peak_acceleration_m_s2': float(acceleration.max()),
            'peak_acceleration_time_s': at(acceleration.argmax())}
    racket = series.motion_of('racket_centre_speed')
    start, end = impact_window(t, racket)
    stress = {}
    for name in series.stress_sets:
        values = series.metric(f'stress_{name}')
        stress[name] = {'unit': f'{WEIGHT_SET_UNITS.get(name, "weight")} x rad',
                        'start': float(values[0]), 'end': float(values[-1]),
                        'start_deg': math.degrees(values[0]),
                        'end_deg': math.degrees(values[-1])}
    energy = series.metric('potential_energy')
    step = series.metric('potential_energy_change_step')
    _, misses = polynomial_node_misses(series)
    worst = int(np.argmax(np.abs(misses)))
    return {
        'source': series.source,
        'source_kind': series.kind,
        'samples': int(len(t)),
        'swing_start_s': float(t[0]),
        'swing_end_s': float(t[-1]),
        'points': peaks,
        'impact_window': {
            'definition': (f'contiguous span around the racket centre\'s peak speed where '
                           f'its speed (linearly interpolated between samples) is at least '
                           f'{IMPACT_SPEED_FRACTION:.0%} of that peak'),
            'threshold_fraction': IMPACT_SPEED_FRACTION,
            'threshold_speed_m_s': float(IMPACT_SPEED_FRACTION * racket.max()),
            'peak_time_s': at(racket.argmax()),
            'start_s': start, 'end_s': end, 'duration_s': end - start},
        'stress': stress,
        'potential_energy_J': {'min': float(energy.min()), 'min_time_s': at(energy.argmin()),
                               'max': float(energy.max()), 'max_time_s': at(energy.argmax())},
        'potential_energy_change_step_J2': {'max': float(step.max()),
                                            'max_time_s': at(step.argmax())},
        'polynomial_fit': {'joint': f'q{POLYNOMIAL_JOINT + 1}',
                           'degree': polynomial_degree(series),
                           'nodes': int(len(misses)),
                           'max_node_miss_deg': float(abs(misses[worst])),
                           'max_node_miss_time_s': float(series.knot_times[worst])},
    }


def format_summary_markdown(summary: Mapping[str, Any], figures: list[str] | tuple = ()) -> str:
    """summary.md: a markdown table of :func:`summarize`'s numbers, then links to figures."""
    rows = [('samples', f'{summary["samples"]}',
             f'{summary["swing_start_s"]:.4f} .. {summary["swing_end_s"]:.4f} s')]
    for point, values in summary['points'].items():
        label = _POINT_LABELS[point]
        rows.append((f'{label} peak speed', f'{values["peak_speed_m_s"]:.2f} m/s',
                     f'{values["peak_speed_time_s"]:.4f} s'))
    for point, values in summary['points'].items():
        label = _POINT_LABELS[point]
        rows.append((f'{label} peak acceleration',
                     f'{values["peak_acceleration_m_s2"]:.0f} m/s^2',
                     f'{values["peak_acceleration_time_s"]:.4f} s'))
    window = summary['impact_window']
    rows.append((f'impact window (racket centre >= {window["threshold_fraction"]:.0%} of '
                 f'peak speed, {window["threshold_speed_m_s"]:.2f} m/s)',
                 f'{window["duration_s"] * 1e3:.1f} ms',
                 f'{window["start_s"]:.4f} .. {window["end_s"]:.4f} s'))
    for name, values in summary['stress'].items():
        unit = values['unit'].split(' x ')[0]
        rows.append((f'stress (eq. 7), {name.replace("_", " ")} weights, start -> end',
                     f'{values["start"]:.3f} -> {values["end"]:.3f} {unit} x rad '
                     f'({values["start_deg"]:.2f} -> {values["end_deg"]:.2f} {unit} x deg)',
                     f'{summary["swing_start_s"]:.4f} -> {summary["swing_end_s"]:.4f} s'))
    energy = summary['potential_energy_J']
    rows.append(('potential energy (eq. 8), min', f'{energy["min"]:.3f} J',
                 f'{energy["min_time_s"]:.4f} s'))
    rows.append(('potential energy (eq. 8), max', f'{energy["max"]:.3f} J',
                 f'{energy["max_time_s"]:.4f} s'))
    step = summary['potential_energy_change_step_J2']
    rows.append(('largest step change of potential energy (eq. 9)', f'{step["max"]:.4g} J^2',
                 f'{step["max_time_s"]:.4f} s'))
    poly = summary['polynomial_fit']
    rows.append((f'degree-{poly["degree"]} polynomial, largest miss of a {poly["joint"]} node',
                 f'{poly["max_node_miss_deg"]:.2f} deg', f'{poly["max_node_miss_time_s"]:.4f} s'))
    lines = ['# Swing report', '', f'Source: `{summary["source"]}` ({summary["source_kind"]})',
             '', '| quantity | value | swing time |', '|---|---|---|']
    lines += [f'| {a} | {b} | {c} |' for a, b, c in rows]
    lines += ['', f'Impact window: {window["definition"]}.']
    if figures:
        lines += ['', '## Figures', '']
        lines += [f'- [{name}]({name})' for name in figures]
    return '\n'.join(lines) + '\n'


# --------------------------------------------------------------------------- figures


def _new_figure() -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=FIGURE_SIZE_IN, dpi=FIGURE_DPI, layout='constrained')
    FigureCanvasAgg(figure)
    return figure


def _deg(values: np.ndarray) -> np.ndarray:
    return np.rad2deg(values)


def _figure4(series: SwingSeries, arm: Any) -> Any:
    fit, _ = polynomial_node_misses(series)
    j = POLYNOMIAL_JOINT
    dense = np.linspace(series.knot_times[0], series.knot_times[-1], 701)
    figure = _new_figure()
    ax = figure.add_subplot(label=f'q{j + 1}')
    ax.plot(series.times, _deg(series.positions[:, j]), '-', color='tab:blue', lw=2,
            label='cubic spline (not-a-knot)')
    ax.plot(dense, _deg(fit(dense)), '--', color='tab:orange', lw=1.8,
            label=f'degree-{polynomial_degree(series)} least-squares polynomial')
    ax.plot(series.knot_times, _deg(series.knot_angles[:, j]), 'o', color='black', ms=5,
            label=f'nodes ({len(series.knot_times)} samples)')
    ax.set_title(f'Figure 4: polynomial fit of degree {polynomial_degree(series)} vs cubic '
                 f'spline, q{j + 1}')
    ax.set_xlabel('swing time (s)')
    ax.set_ylabel(f'q{j + 1} (deg)')
    ax.grid(alpha=0.3)
    ax.legend(loc='best')
    return figure


def _spline_figure(series: SwingSeries, joints: range, number: int) -> Any:
    figure = _new_figure()
    axes = figure.subplots(len(joints), 1, sharex=True)
    for ax, j in zip(axes, joints):
        ax.set_label(f'q{j + 1}')
        ax.plot(series.times, _deg(series.positions[:, j]), '-', color=f'C{j}', lw=1.8,
                label='cubic spline')
        ax.plot(series.knot_times, _deg(series.knot_angles[:, j]), 'o', color='black', ms=4,
                label='nodes')
        ax.set_ylabel(f'q{j + 1} (deg)')
        ax.grid(alpha=0.3)
    axes[0].legend(loc='best', fontsize='small')
    axes[0].set_title(f'Figure {number}: cubic spline interpolation of q{joints[0] + 1} '
                      f'through q{joints[-1] + 1}')
    axes[-1].set_xlabel('swing time (s)')
    return figure


def _figure5(series: SwingSeries, arm: Any) -> Any:
    return _spline_figure(series, range(0, 3), 5)


def _figure6(series: SwingSeries, arm: Any) -> Any:
    return _spline_figure(series, range(3, 6), 6)


def _figure7(series: SwingSeries, arm: Any) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    cm = series.points * 100.0  # (N, 4, 3) in cm
    n = len(cm)
    # A 3-D axes does not take part in constrained layout: place it and the legend by hand.
    figure = Figure(figsize=FIGURE_SIZE_IN, dpi=FIGURE_DPI)
    FigureCanvasAgg(figure)
    ax = figure.add_axes((0.0, -0.02, 0.68, 0.98), projection='3d', label='swing')
    # One polyline shoulder-elbow-wrist-racket centre per sample, NaN between samples.
    chain = np.full((n, 5, 3), np.nan)
    chain[:, :4] = cm
    chain = chain.reshape(-1, 3)
    ax.plot(chain[:, 0], chain[:, 1], chain[:, 2], '-', color='0.6', lw=0.5,
            label=f'arm at each of the {n} samples')
    peak = int(np.argmax(series.motion_of('racket_centre_speed')))
    ax.plot(cm[peak, :, 0], cm[peak, :, 1], cm[peak, :, 2], '-', color='black', lw=2.2,
            label=f'arm at peak racket speed,\n{series.times[peak]:.4f} s')
    ax.plot(cm[:1, 0, 0], cm[:1, 0, 1], cm[:1, 0, 2], 'o', color='black', ms=6,
            label='shoulder (fixed)')
    for k, point in enumerate(('elbow', 'wrist', 'racket_centre'), start=1):
        ax.plot(cm[:, k, 0], cm[:, k, 1], cm[:, k, 2], '.-', color=_POINT_COLOURS[point],
                lw=1.2, ms=2, label=f'{_POINT_LABELS[point]} path')
    ax.plot(cm[:1, 3, 0], cm[:1, 3, 1], cm[:1, 3, 2], '^', color='tab:red', ms=7,
            label=f'racket centre at start, {series.times[0]:.2f} s')
    ax.plot(cm[-1:, 3, 0], cm[-1:, 3, 1], cm[-1:, 3, 2], 's', color='tab:red', ms=7,
            label=f'racket centre at end, {series.times[-1]:.2f} s')
    ax.set_box_aspect(np.ptp(cm.reshape(-1, 3), axis=0), zoom=0.95)
    ax.set_xlabel('x (cm)')
    ax.set_ylabel('y (cm)')
    ax.set_zlabel('z: height (cm)')
    ax.view_init(elev=28, azim=-58)
    figure.suptitle(f'Figure 7: the swing, {n} samples over '
                    f'{series.times[-1] - series.times[0]:.2f} s (world frame, z up, cm)',
                    fontsize='medium')
    figure.legend(*ax.get_legend_handles_labels(), loc='center left',
                  bbox_to_anchor=(0.70, 0.5), fontsize='small', frameon=False)
    return figure


def _figure8(series: SwingSeries, arm: Any) -> Any:
    figure = _new_figure()
    speed_ax, acc_ax = figure.subplots(2, 1, sharex=True)
    speed_ax.set_label('speed')
    acc_ax.set_label('acceleration')
    start, end = impact_window(series.times, series.motion_of('racket_centre_speed'))
    for ax, quantity in ((speed_ax, 'speed'), (acc_ax, 'acceleration')):
        ax.axvspan(start, end, color='gold', alpha=0.3,
                   label=f'impact window: racket centre $\\geq$ {IMPACT_SPEED_FRACTION:.0%} '
                   'of peak speed')
        for point in _MOVING_POINTS:
            ax.plot(series.times, series.motion_of(f'{point}_{quantity}'),
                    _POINT_STYLES[point], color=_POINT_COLOURS[point], lw=1.8,
                    label=_POINT_LABELS[point])
        ax.grid(alpha=0.3)
    speed_ax.set_ylabel('speed (m/s)')
    acc_ax.set_ylabel('acceleration (m/s$^2$)')
    acc_ax.set_xlabel('swing time (s)')
    speed_ax.set_title('Figure 8: speed (above) and acceleration (below) of the joint points; '
                       f'impact window {start:.4f}-{end:.4f} s', fontsize='medium')
    top = max(series.motion_of(f'{point}_speed').max() for point in _MOVING_POINTS)
    speed_ax.set_ylim(0.0, 1.25 * top)  # room for the legend above the curves
    handles, labels = speed_ax.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: labels[i].startswith('impact'))
    speed_ax.legend([handles[i] for i in order], [labels[i] for i in order], loc='upper left',
                    ncols=4, fontsize='small')
    return figure


def _joint_stress_set(arm: Any) -> str:
    return (JOINT_STRESS_WEIGHT_SET if JOINT_STRESS_WEIGHT_SET in arm.weight_sets
            else next(iter(arm.weight_sets)))


def _figure9(series: SwingSeries, arm: Any) -> Any:
    from .metrics import joint_stress

    set_name = _joint_stress_set(arm)
    unit = WEIGHT_SET_UNITS.get(set_name, 'weight')
    terms = _deg(joint_stress(series.positions, arm.weights(set_name),
                              arm.neutral_posture_rad))
    figure = _new_figure()
    joint_ax, total_ax = figure.subplots(2, 1, sharex=True)
    joint_ax.set_label('joint_stress')
    total_ax.set_label('total_stress')
    for j in range(6):
        joint_ax.plot(series.times, terms[:, j], '-', color=f'C{j}', lw=1.6, label=f'q{j + 1}')
    joint_ax.set_ylabel(f'w$_i$ |q$_i$ - q$_i^N$|\n({unit} × deg)')
    joint_ax.set_title(f'Figure 9: stress (eq. 7) per joint, {set_name.replace("_", " ")} '
                       'weights (above), and total per weight set (below)', fontsize='medium')
    joint_ax.legend(loc='upper left', ncols=4, fontsize='small')
    for k, name in enumerate(series.stress_sets):
        label = f'{name.replace("_", " ")} ({WEIGHT_SET_UNITS.get(name, "weight")})'
        total_ax.plot(series.times, _deg(series.metric(f'stress_{name}')), '-',
                      color=f'C{k + 6}', lw=1.8, label=label)
    total_ax.set_ylabel('total stress\n(weight × deg)')
    total_ax.set_xlabel('swing time (s)')
    total_ax.legend(loc='upper left', fontsize='small', title='weights (unit)',
                    title_fontsize='small')
    for ax in (joint_ax, total_ax):
        ax.grid(alpha=0.3)
    return figure


def _figure10(series: SwingSeries, arm: Any) -> Any:
    figure = _new_figure()
    energy_ax, change_ax = figure.subplots(2, 1, sharex=True)
    energy_ax.set_label('potential_energy')
    change_ax.set_label('potential_energy_change')
    energy_ax.plot(series.times, series.metric('potential_energy'), '-', color='tab:purple',
                   lw=1.8, label='potential energy, eq. 8 (sum of m g h)')
    energy_ax.set_ylabel('potential energy (J)')
    energy_ax.set_title('Figure 10: potential energy (above) and its change from sample to '
                        'sample (below)', fontsize='medium')
    change_ax.plot(series.times, series.metric('potential_energy_change_step'), '-',
                   color='tab:brown', lw=1.8,
                   label='step change from the previous sample, eq. 9: '
                   'sum (m g)$^2$ ($\\Delta$h)$^2$')
    change_ax.set_ylabel('energy change (J$^2$)')
    change_ax.set_xlabel('swing time (s)')
    for ax in (energy_ax, change_ax):
        ax.grid(alpha=0.3)
        ax.legend(loc='best', fontsize='small')
    return figure


#: (file name, what it shows, how to draw it), in the paper's order.
FIGURES: tuple[tuple[str, str, Callable[[SwingSeries, Any], Any]], ...] = (
    ('fig4_polynomial_vs_spline_q1.png', 'degree-10 polynomial vs spline, q1', _figure4),
    ('fig5_splines_q1_q3.png', 'splines q1..q3 with nodes', _figure5),
    ('fig6_splines_q4_q6.png', 'splines q4..q6 with nodes', _figure6),
    ('fig7_swing_3d.png', 'the 3-D swing', _figure7),
    ('fig8_speed_acceleration.png', 'speed and acceleration of the joint points', _figure8),
    ('fig9_stress.png', 'stress per joint and per weight set', _figure9),
    ('fig10_potential_energy.png', 'potential energy and its step change', _figure10),
)


def figure_lines(figure: Any) -> dict[str, np.ndarray]:
    """Every labelled line of a figure: ``'<axes label>/<line label>'`` -> (n, 2 or 3) data."""
    lines = {}
    for ax in figure.axes:
        for line in ax.get_lines():
            label = line.get_label()
            if label.startswith('_'):
                continue
            if hasattr(line, 'get_data_3d'):
                data = np.column_stack([np.asarray(v, dtype=float) for v in line.get_data_3d()])
            else:
                data = np.asarray(line.get_xydata(), dtype=float)
            lines[f'{ax.get_label()}/{label}'] = data
    return lines


def _save(figure: Any, path: Path) -> None:
    """Render on the Agg canvas and write a 256-colour palette PNG (Pillow, which matplotlib
    requires): line plots look the same as full colour at a third of the bytes."""
    from PIL import Image

    figure.canvas.draw()
    rgb = np.asarray(figure.canvas.buffer_rgba())[..., :3]
    image = Image.fromarray(np.ascontiguousarray(rgb)).quantize(colors=256)
    try:
        image.save(path, format='PNG', optimize=True)
    except OSError as exc:
        raise ReportError(f'{path}: cannot write the figure: '
                          f'{exc.strerror or _first_line(exc)}') from None


def _write_text(path: Path, text: str) -> None:
    try:
        path.write_text(text, encoding='utf-8')
    except OSError as exc:
        raise ReportError(f'{path}: cannot write: {exc.strerror or _first_line(exc)}') from None


# --------------------------------------------------------------------------- entry points


def write_report(source: Path | str, out_dir: Path | str, *, arm: Any = None,
                 progress: bool = True) -> Report:
    """Figures 4-10, summary.json and summary.md of a swing file or a bag, into ``out_dir``.

    ``arm`` (an :class:`~swing_arm_ros.arm_model.ArmModel`, default the paper's) samples a
    swing file and weights Figure 9's per-joint terms; a bag's own metrics are plotted as
    recorded. ``progress`` shows a tqdm bar over the figures on a terminal (stderr).

    Raises:
        SwingFileError: a bad swing file. BagError: a missing, unreadable or incomplete bag.
        ReportError: ``out_dir`` cannot be created or written.
    """
    from tqdm import tqdm

    from .arm_model import ArmModel

    arm = arm or ArmModel()
    out_dir = Path(out_dir)
    series = load_series(source, arm)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ReportError(f'{out_dir}: exists and is not a directory; choose another '
                          '--out') from None
    except OSError as exc:
        raise ReportError(f'{out_dir}: cannot create the report directory: '
                          f'{exc.strerror}') from None

    summary = summarize(series)
    figures: dict[str, FigureData] = {}
    files: list[Path] = []
    bar = tqdm(FIGURES, desc='report figures', unit='fig', file=sys.stderr, leave=False,
               disable=None if progress else True)
    try:
        for name, title, draw in bar:
            bar.set_postfix_str(name)  # the figure being drawn
            figure = draw(series, arm)
            path = out_dir / name
            _save(figure, path)
            width, height = figure.canvas.get_width_height()
            figures[name] = FigureData(file=path, title=title, lines=figure_lines(figure),
                                       size_px=(int(width), int(height)))
            files.append(path)
    finally:
        bar.close()
    json_path, md_path = out_dir / SUMMARY_JSON, out_dir / SUMMARY_MD
    _write_text(json_path, json.dumps(summary, indent=2, allow_nan=False) + '\n')
    _write_text(md_path, format_summary_markdown(summary, [name for name, _, _ in FIGURES]))
    files += [json_path, md_path]
    return Report(out_dir=out_dir, files=tuple(files), summary=summary, figures=figures)


def _cmd_report(args: argparse.Namespace) -> int:
    from .arm_model import load_arm_model

    arm = load_arm_model(args.arm) if args.arm else None
    report = write_report(args.source, args.out, arm=arm, progress=True)
    print(format_summary_markdown(report.summary), end='')
    print(f'\nwrote {len(report.files)} files to {report.out_dir}')
    return 0


def add_report_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``swing-arm report BAG_OR_SWING_CSV --out DIR [--arm ARM_YAML]``."""
    parser = subparsers.add_parser(
        'report', help='draw the paper\'s Figures 4-10 and a summary of a swing file or a bag',
        description='Draw the paper\'s Figures 4-10 (PNG, 800 x 500) and write summary.json '
        'and summary.md for a swing file (sampled every 0.0035 s) or a bag written by '
        'swing-arm simulate.')
    parser.add_argument('source', type=Path, metavar='BAG_OR_SWING_CSV',
                        help='a rosbag2 bag directory or a swing file (CSV)')
    parser.add_argument('--out', type=Path, required=True, metavar='DIR',
                        help='directory for the figures and summaries (created if missing; '
                        'the report\'s own files in it are replaced)')
    parser.add_argument('--arm', type=Path, metavar='ARM_YAML',
                        help='arm parameters (YAML) for sampling a swing file and for '
                        'Figure 9\'s per-joint weights')
    parser.set_defaults(func=_cmd_report)
    return parser
