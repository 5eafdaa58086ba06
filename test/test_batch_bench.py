"""The benchmark's batch row (``swing-arm bench --batch``), run small: its runs, and the
overhead and speed-up it derives from their wall times."""

from __future__ import annotations

import pytest

from swing_arm_ros.apps.bench.batch_bench import batch_benchmark, noisy_copies
from swing_arm_ros.apps.bench.table import evaluate_targets, format_report, machine_info
from swing_arm_ros.model.swing.swing_file import load_swing

from conftest import FOREHAND_CSV


def test_noisy_copies_keep_the_times_and_the_start_and_move_the_rest(tmp_path):
    paths = noisy_copies(FOREHAND_CSV, tmp_path, 3, seed=1)
    shipped = load_swing(FOREHAND_CSV)
    copies = [load_swing(p) for p in paths]
    assert (copies[0].angles_deg == shipped.angles_deg).all()
    for copy in copies[1:]:
        assert (copy.times == shipped.times).all()
        assert (copy.angles_deg[0] == shipped.angles_deg[0]).all()
        change = copy.angles_deg[1:] - shipped.angles_deg[1:]
        assert 0.5 < change.std() < 1.5  # N(0, 1 deg), 102 draws
    assert (copies[1].angles_deg != copies[2].angles_deg).any()


@pytest.mark.slow
def test_the_batch_row_times_a_loop_and_two_clusters():
    # 5 solver iterations: too few to meet the impact, so each optimization is a failed row,
    # quickly, in every run alike
    results = batch_benchmark(trials=2, max_iterations=5, log=lambda _text: None)
    loop, one, two = results['runs']
    assert [r['workers'] for r in results['runs']] == [1, 1, 2]
    assert [r['failed'] for r in results['runs']] == [2, 2, 2]
    assert 0 < one['cluster_start_s'] < one['wall_s']
    assert results['overhead_per_trial_s'] == pytest.approx((one['wall_s'] - loop['wall_s']) / 2)
    assert results['cpu_overhead_percent'] == pytest.approx(
        100 * (one['cpu_s'] - loop['cpu_s']) / loop['cpu_s'])
    assert one['cpu_s'] > 0 and loop['cpu_s'] > 0
    assert results['speedup_2_workers'] == pytest.approx(one['wall_s'] / two['wall_s'])
    full = {'machine': machine_info(), 'created': 'now', 'batch': results}
    full['targets'] = evaluate_targets(full)
    assert [t['name'] for t in full['targets']] == ['batch_engine_overhead']
    assert '**swing-arm batch** (2 trials' in format_report(full)
