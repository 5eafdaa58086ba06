"""Live: the bare rclpy chain and the real pipeline as separate processes, at the paper's
rate, at 1 kHz and at the highest rate each holds; latency, loss and CPU per process."""

from __future__ import annotations

import math
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ...lifetime import child_environment
from ...nodes import parameter_arguments, read_stats, stats_environment
from .settings import HELD_P50_MS, HELD_SHARE, PAPER_RATE, STARTUP_TIMEOUT, STOP_TIMEOUT, WARMUP_S
from .stalls import find_stalls

# --------------------------------------------------------------------------------------


class IsolationError(RuntimeError):
    """Live runs refused: DDS could reach beyond this host."""


def require_localhost_discovery() -> None:
    """Refuse live runs unless ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST is set."""
    value = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')
    if value != 'LOCALHOST':
        raise IsolationError(
            'live runs need ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST so that DDS stays on this '
            f'host (it is {value!r}); run `test/isolated.sh swing-arm bench` (make bench), '
            'or use --no-live')


def network_interfaces() -> list[str]:
    try:
        with open('/proc/self/net/dev') as dev:
            return sorted(line.split(':')[0].strip() for line in dev.readlines()[2:])
    except OSError:  # pragma: no cover - not Linux
        return []


def cpu_seconds(pid: int) -> float | None:
    """utime + stime of a process, seconds (None once it is gone)."""
    try:
        with open(f'/proc/{pid}/stat') as stat:
            fields = stat.read().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def resident_mib(pid: int) -> float | None:
    """A process's resident memory (VmRSS), MiB (None once it is gone)."""
    try:
        with open(f'/proc/{pid}/status') as status:
            for line in status:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


@dataclass
class LiveProcess:
    role: str
    popen: subprocess.Popen
    out: Path
    err: Path
    #: It did not stop when asked (see :meth:`stop`).
    hung: bool = False

    def log(self) -> str:
        return self.err.read_text(errors='replace') if self.err.exists() else ''

    def stats(self) -> dict[str, Any]:
        found = read_stats(self.out.with_suffix('.stats'))
        return found[0] if found else {}

    def stop(self, sig: int = signal.SIGINT) -> int:
        """Send ``sig`` and return the exit status. A process that does not stop within
        STOP_TIMEOUT gets SIGABRT (its Python stacks go to its log: PYTHONFAULTHANDLER, see
        :func:`live_environment`), then SIGKILL; :attr:`hung` says so."""
        if self.popen.poll() is None:
            self.popen.send_signal(sig)
        try:
            return self.popen.wait(timeout=STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            self.hung = True
            self.popen.send_signal(signal.SIGABRT)
            try:
                return self.popen.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                return self.popen.wait()


#: The chains: per role, the module (and arguments) to run. ``bare`` is the baseline, a bare
#: rclpy chain written with message classes; ``bare-raw`` its floor, without (de)serializing.
CHAINS = {
    'bare': {role: ['swing_arm_ros.apps.bench.bare_chain', role]
             for role in ('recorder', 'relay', 'publisher')},
    'pipeline': {'recorder': ['swing_arm_ros.nodes.metrics_node'],
                 'relay': ['swing_arm_ros.nodes.kinematics_node'],
                 'publisher': ['swing_arm_ros.nodes.trajectory_node']},
}
CHAINS['bare-raw'] = CHAINS['bare']
#: What each role is in the pipeline, for the tables.
ROLE_NODES = {'publisher': 'trajectory_node', 'relay': 'kinematics_node',
              'recorder': 'metrics_node'}


def swing_sampling(rate: float, duration: float, swing_seconds: float) -> tuple[float, int]:
    """(sample_period, samples) for one pass of a swing to last ``duration`` s at ``rate``.

    The run plays the swing once (no loop) and ends with /swing/end while every node stays
    up, so nothing is in flight when a process stops (a publisher that exits right after
    publishing can take its last samples with it): the period is the swing's length over
    ``samples - 1`` and the playback speed is ``rate x period``. The paper's rate, 285.7
    samples/s (its 0.0035 s samples at playback speed 1), for 5 s is the 0.35 s swing
    sampled every 0.000245 s at playback speed 0.07: the same message rate, more samples.
    """
    samples = max(int(round(rate * duration)), 10)
    return swing_seconds / (samples - 1), samples


def _chain_params(chain: str, role: str, rate: float, executor: str, bag: Path,
                  duration: float) -> dict[str, Any]:
    params: dict[str, Any] = {'executor': executor}
    if chain != 'pipeline':
        params['style'] = 'raw' if chain == 'bare-raw' else 'typed'
    if role == 'recorder':
        params['bag_directory'] = bag
    elif role == 'publisher':
        from ...defaults import default_swing_path
        from ...model.swing.swing_file import load_swing

        swing_file = default_swing_path()
        period, samples = swing_sampling(rate, duration, load_swing(swing_file).duration)
        params['start_delay'] = 0.5
        if chain == 'pipeline':
            params.update({'swing_file': swing_file, 'sample_period': period,
                           'playback_speed': rate * period, 'loop': False,
                           'wait_for_subscribers': True})
        else:
            params.update({'rate': float(rate), 'samples': samples})
    return params


_domain_counter = iter(range(10**6))


def live_environment(log_dir: Path) -> dict[str, str]:
    """Child environment: DDS on this host only, a fresh ROS domain per run, logs kept apart;
    the child ends with this process (:mod:`swing_arm_ros.lifetime`)."""
    env = child_environment()
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    base = int(os.environ.get('ROS_DOMAIN_ID', '0') or 0)
    env['ROS_DOMAIN_ID'] = str(1 + (base + next(_domain_counter)) % 100)
    env['ROS_LOG_DIR'] = str(log_dir / 'ros_log')
    env['PYTHONUNBUFFERED'] = '1'
    env['PYTHONFAULTHANDLER'] = '1'  # a process that hangs dumps its stacks on SIGABRT
    return env


def _start_process(role: str, module_args: list[str], params: dict[str, Any], log_dir: Path,
                   env: dict[str, str]) -> LiveProcess:
    args = [sys.executable, '-m', *module_args, '--ros-args', *parameter_arguments(params)]
    out, err = log_dir / f'{role}.out', log_dir / f'{role}.err'
    with open(out, 'wb') as o, open(err, 'wb') as e:
        popen = subprocess.Popen(args, stdout=o, stderr=e, start_new_session=True,
                                 env=stats_environment(env, out.with_suffix('.stats')))
    return LiveProcess(role=role, popen=popen, out=out, err=err)


def _percentiles(values_ms: np.ndarray) -> dict[str, float | None]:
    if len(values_ms) == 0:
        return {'p50': None, 'p99': None, 'max': None}
    p50, p99 = np.percentile(values_ms, [50, 99])
    return {'p50': float(p50), 'p99': float(p99), 'max': float(values_ms.max())}


def read_live_bag(bag: Path) -> dict[str, Any]:
    """Per-topic counts, (stamp, log time) of the samples, their poses and their metrics, and
    where the bag's later files (its splits) begin, from a run's bag."""
    import yaml
    from rosbags.rosbag2 import Reader

    stamp = struct.Struct('<iI')
    wanted = ('/swing/joint_trajectory', '/arm/poses', '/swing/metrics')
    pairs: dict[str, list[tuple[int, int]]] = {topic: [] for topic in wanted}
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        connections = [c for c in reader.connections if c.topic in wanted]
        for conn, log_time, raw in reader.messages(connections=connections):
            sec, nanosec = stamp.unpack_from(raw, 4)
            pairs[conn.topic].append((sec * 1_000_000_000 + nanosec, log_time))
    files = yaml.safe_load((bag / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information'].get('files') or []
    return {'counts': counts,
            'split_starts_ns': [f['starting_time']['nanoseconds_since_epoch'] for f in files[1:]],
            **{topic: np.array(items, dtype=np.int64).reshape(-1, 2)
               for topic, items in pairs.items()}}


def _wait_for_log(proc: LiveProcess, text: str, timeout: float,
                  procs: dict[str, LiveProcess]) -> None:
    """Until ``proc`` logs ``text``; RuntimeError (with the logs) on a timeout or a death."""
    deadline = time.monotonic() + timeout
    while text not in proc.log():
        died = [p.role for p in procs.values() if p.popen.poll() is not None]
        if died or time.monotonic() > deadline:
            logs = '\n'.join(f'--- {p.role}\n{p.log()[-1500:]}' for p in procs.values())
            raise RuntimeError(f'{", ".join(died) + " exited" if died else "timed out"} '
                               f'waiting for {text!r}\n{logs}')
        time.sleep(0.02)


def _wait_until_idle(pids: Sequence[int], *, timeout: float, quiet: float = 0.3) -> None:
    """Until the processes used no CPU for ``quiet`` s: what was in flight is through."""
    deadline = time.monotonic() + timeout
    last, idle_since = None, None
    while time.monotonic() < deadline:
        used = sum(cpu_seconds(pid) or 0.0 for pid in pids)
        if used == last:
            idle_since = idle_since or time.monotonic()
            if time.monotonic() - idle_since >= quiet:
                return
        else:
            idle_since = None
        last = used
        time.sleep(0.05)


def live_run(chain: str, executor: str, rate: float, duration: float, *,
             label: str, work_dir: Path, log: Callable[[str], None]) -> dict[str, Any]:
    """One run of a chain: one pass of the swing at ``rate`` samples/s lasting ``duration`` s
    (see :func:`swing_sampling`), then, once everything is through, SIGINT to each process."""
    from ...messages import topics

    run_dir = Path(tempfile.mkdtemp(prefix=f'{chain}_{executor}_', dir=work_dir))
    bag = run_dir / 'bag'
    env = live_environment(run_dir)
    procs: dict[str, LiveProcess] = {}
    result: dict[str, Any] = {'chain': chain, 'executor': executor, 'label': label,
                              'target_hz': rate, 'duration_s': duration}
    problems: list[str] = []
    codes: dict[str, int | None] = {}
    pids: dict[str, int] = {}
    cpu0: dict[str, float | None] = {}
    cpu1: dict[str, float | None] = {}
    wall0 = wall1 = 0.0
    rss: dict[str, float | None] = {}
    try:
        for role in ('recorder', 'relay', 'publisher'):
            procs[role] = _start_process(role, CHAINS[chain][role], _chain_params(
                chain, role, rate, executor, bag, duration), run_dir, env)
        pids = {role: p.popen.pid for role, p in procs.items()}
        publisher = procs['publisher']
        _wait_for_log(publisher, 'swing started', STARTUP_TIMEOUT, procs)
        time.sleep(WARMUP_S)
        cpu0 = {role: cpu_seconds(pid) for role, pid in pids.items()}
        wall0 = time.monotonic()
        _wait_for_log(publisher, 'swing ended', 2 * duration + 30.0, procs)
        cpu1 = {role: cpu_seconds(pid) for role, pid in pids.items()}
        wall1 = time.monotonic()
        rss = {role: resident_mib(pid) for role, pid in pids.items()}
        _wait_until_idle([pids['relay'], pids['recorder']], timeout=30.0)
        for role in ('publisher', 'relay', 'recorder'):
            codes[role] = procs[role].stop()
    except RuntimeError as exc:
        problems.append(str(exc))
    finally:
        for proc in procs.values():
            if proc.popen.poll() is None:
                proc.popen.kill()
                proc.popen.wait()
    stats = {role: proc.stats() for role, proc in procs.items()}
    problems += [f'{role} did not stop within {STOP_TIMEOUT:g} s of SIGINT; its log ends: '
                 f'{procs[role].log()[-1500:]}' for role in codes if procs[role].hung]
    problems += [f'{role} exited with {code}' for role, code in codes.items()
                 if code != 0 and not procs[role].hung]
    problems += [f'{role} printed no stats' for role, s in stats.items() if not s]
    wall = max(wall1 - wall0, 1e-9)
    cpu = {ROLE_NODES[role] if chain == 'pipeline' else f'bare_{role}':
           (None if cpu0.get(role) is None or cpu1.get(role) is None
            else 100.0 * (cpu1[role] - cpu0[role]) / wall)
           for role in ('publisher', 'relay', 'recorder') if role in pids}
    result['cpu_percent'] = cpu
    result['cpu_percent_total'] = sum(v for v in cpu.values() if v is not None)
    result['rss_mib'] = {ROLE_NODES[role] if chain == 'pipeline' else f'bare_{role}':
                         rss.get(role) for role in ('publisher', 'relay', 'recorder')
                         if role in pids}
    result['cpu_share_of_machine'] = result['cpu_percent_total'] / (os.cpu_count() or 1)
    recorded = read_live_bag(bag) if (bag / 'metadata.yaml').exists() else None
    if recorded is None:
        problems.append('no complete bag')
        result.update(problems=problems, held=False, lost=None)
        shutil.rmtree(run_dir, ignore_errors=True)
        return result
    published = stats['publisher'].get('published', {})
    samples = int(published.get('/swing/joint_trajectory', 0))
    lost_by_topic = {t: samples - int(recorded['counts'].get(t, 0))
                     for t in topics.SAMPLE_TOPICS if t != topics.TF}  # /tf: not over DDS
    samples_ns = recorded['/swing/joint_trajectory']
    metrics_ns = recorded['/swing/metrics']
    first = samples_ns[:, 0].min() if len(samples_ns) else 0
    last = samples_ns[:, 0].max() if len(samples_ns) else 0
    window_start = first + int(WARMUP_S * 1e9)
    steady = samples_ns[samples_ns[:, 0] >= window_start]
    steady_metrics = metrics_ns[metrics_ns[:, 0] >= window_start]
    window_s = max((last - window_start) / 1e9, 1e-9)
    published_hz = (len(steady) - 1) / window_s if len(steady) > 1 else 0.0
    received = np.count_nonzero((metrics_ns[:, 1] >= window_start) & (metrics_ns[:, 1] <= last))
    received_hz = received / window_s
    lost = int(sum(max(v, 0) for v in lost_by_topic.values()))
    latency = _percentiles((steady_metrics[:, 1] - steady_metrics[:, 0]) / 1e6)
    held = (lost == 0 and not problems and received_hz >= HELD_SHARE * rate
            and latency['p50'] is not None and latency['p50'] <= HELD_P50_MS)
    stalls = find_stalls(joint=samples_ns, poses=recorded['/arm/poses'], metrics=metrics_ns,
                         from_ns=window_start, first_ns=first,
                         split_starts_ns=recorded['split_starts_ns'])
    result.update({
        'samples': samples, 'published_hz': published_hz, 'received_hz': received_hz,
        'lost': lost, 'lost_by_topic': lost_by_topic, 'held': bool(held),
        'latency_ms': latency,
        'stalls': [{**asdict(stall), 'text': stall.describe()} for stall in stalls],
        'one_hop_ms': _percentiles((steady[:, 1] - steady[:, 0]) / 1e6),
        'recorded': recorded['counts'], 'problems': problems,
        'stats': {role: {k: v for k, v in s.items() if k != 'bag'} for role, s in stats.items()},
    })
    log(f'    {chain:8s} {executor:6s} {label:6s} {rate:7.1f} Hz: published '
        f'{published_hz:7.1f}/s, recorded metrics {received_hz:7.1f}/s, lost {lost}, '
        f'p50 {result["latency_ms"]["p50"] or float("nan"):.2f} ms, CPU '
        f'{result["cpu_percent_total"]:.0f} %{"" if held else "  (not held)"}')
    shutil.rmtree(run_dir, ignore_errors=True)
    return result


def find_max_rate(chain: str, executor: str, duration: float, *, start: dict[str, Any],
                  steps: int, work_dir: Path, log: Callable[[str], None],
                  ceiling: float = 12_000.0) -> dict[str, Any]:
    """The highest rate a chain holds (see :data:`HELD_SHARE`), by a short search.

    From a run at ``start['target_hz']``: up by 1.5x while held (down by 1.5x while not),
    then ``steps`` bisections (geometric) between the last held and the first failed rate.
    The machine is shared, so a rate that fails is run once more before it counts as failed
    (a hiccup elsewhere can spoil a run; nothing can make a run hold that could not).
    """
    runs: list[dict[str, Any]] = []

    def attempt(rate: float) -> dict[str, Any]:
        for _ in range(2):
            run = live_run(chain, executor, rate, duration, label='search', work_dir=work_dir,
                           log=log)
            runs.append(run)
            if run.get('held'):
                break
        return run

    if not start.get('held'):
        start = attempt(start['target_hz'])
    held = start if start.get('held') else None
    failed = None if start.get('held') else start
    rate = start['target_hz']
    for _ in range(8):
        if held is not None and failed is not None:
            break
        rate = rate * 1.5 if failed is None else rate / 1.5
        if rate > ceiling or rate < 20:
            break
        run = attempt(rate)
        if run.get('held'):
            held = run if held is None or run['target_hz'] > held['target_hz'] else held
        else:
            failed = run if failed is None or run['target_hz'] < failed['target_hz'] else failed
    for _ in range(steps):
        if held is None or failed is None:
            break
        run = attempt(math.sqrt(held['target_hz'] * failed['target_hz']))
        if run.get('held'):
            held = run
        else:
            failed = run
    return {'chain': chain, 'executor': executor,
            'max_held_hz': held['target_hz'] if held else None,
            'max_held_received_hz': held['received_hz'] if held else None,
            'first_failed_hz': failed['target_hz'] if failed else None,
            'runs': runs}


def parse_rates(text: str) -> list[tuple[str, float]]:
    """'paper,1000' -> [('paper', 285.7...), ('1kHz', 1000.0)]."""
    out = []
    for item in text.split(','):
        item = item.strip()
        if not item:
            continue
        if item == 'paper':
            out.append(('paper', PAPER_RATE))
        else:
            value = float(item)
            if not value > 0:
                raise ValueError(f'rate must be positive, got {item}')
            out.append((f'{value / 1000:g}kHz' if value >= 1000 else f'{value:g}Hz', value))
    return out


def live_benchmark(*, executors: Sequence[str], rates: Sequence[tuple[str, float]],
                   duration: float, search: bool, search_duration: float, search_steps: int,
                   floor: bool, log: Callable[[str], None]) -> dict[str, Any]:
    """Section 2: per executor, the bare chain and the pipeline at each rate and their highest
    rates held; with ``floor``, the raw-bytes bare chain at each rate too."""
    require_localhost_discovery()
    work_dir = Path(tempfile.mkdtemp(prefix='swing_arm_bench_live_'))
    runs: list[dict[str, Any]] = []
    searches: list[dict[str, Any]] = []
    chains = [('bare', search), ('pipeline', search)] + ([('bare-raw', False)] if floor else [])
    try:
        for executor in executors:
            for chain, with_search in chains:
                log(f'  live: {chain} chain, {executor} executor')
                fixed = [live_run(chain, executor, rate, duration, label=label,
                                  work_dir=work_dir, log=log) for label, rate in rates]
                runs += fixed
                if with_search:
                    start = max(fixed, key=lambda r: r['target_hz'])
                    searches.append(find_max_rate(chain, executor, search_duration,
                                                  start=start, steps=search_steps,
                                                  work_dir=work_dir, log=log))
    finally:
        shutil.rmtree(work_dir, ignore_errors=True)
    return {'duration_s': duration, 'search_duration_s': search_duration,
            'warmup_s': WARMUP_S, 'held_rule': {
                'lost': 0, 'recorded_share_of_target': HELD_SHARE,
                'p50_latency_ms_at_most': HELD_P50_MS},
            'interfaces': network_interfaces(), 'runs': runs, 'max_rate': searches}
