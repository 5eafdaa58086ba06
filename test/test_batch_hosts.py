"""``swing-arm batch --scheduler`` across "hosts": a ``dask scheduler`` in one network
namespace and two ``dask worker`` processes in another, joined by a veth pair
(all inside test/isolated.sh's private namespace, none in the test process's own).

The workers' namespace also hides the test's directory behind a tmpfs of its own, so they
share no filesystem with the batch: ``--transfer auto`` must find that out and send inputs
and results as bytes. The table equals that of a local run of the same inputs.
"""

from __future__ import annotations

import signal
import subprocess
import uuid

import pyarrow.parquet as pq
import pytest

from conftest import FOREHAND_CSV
from ros_processes import BIN, require_isolation
from test_batch import write_noisy_swing
from test_batch_faults import TIMEOUT, _wait

SUBNET = '10.78.0'


def _ip(*args: str) -> None:
    subprocess.run(['ip', *args], check=True, capture_output=True)


@pytest.fixture
def two_hosts():
    """Namespaces 'head' (10.78.0.1) and 'node' (10.78.0.2), joined by one veth pair: the
    test process's own namespace gets no interface (other tests beside this one check that
    theirs holds only loopback)."""
    require_isolation()
    tag = uuid.uuid4().hex[:6]
    names = {'head': f'bh{tag}', 'node': f'bn{tag}'}
    ends = [f'vb{tag}1', f'vb{tag}2']
    for ns in names.values():
        _ip('netns', 'add', ns)
    # made in the head namespace with its peer in the node one: never, not even for an
    # instant, in the test process's own (another worker's isolation check would see it)
    _ip('-n', names['head'], 'link', 'add', ends[0], 'type', 'veth', 'peer', 'name', ends[1],
        'netns', names['node'])
    for n, (ns, end) in enumerate(zip(names.values(), ends), start=1):
        _ip('-n', ns, 'addr', 'add', f'{SUBNET}.{n}/24', 'dev', end)
        _ip('-n', ns, 'link', 'set', end, 'up')
        _ip('-n', ns, 'link', 'set', 'lo', 'up')
    procs: list[subprocess.Popen] = []
    yield names, procs
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
    for proc in procs:
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)
    for ns in names.values():  # deleting a namespace deletes its end of the pair, and the pair
        subprocess.run(['ip', 'netns', 'delete', ns], check=False)


def _table(out) -> list[dict]:
    rows = pq.read_table(out / 'results.parquet').to_pylist()
    return sorted(({k: v for k, v in r.items() if k != 'seconds'} for r in rows),
                  key=lambda r: (r['trial'], r['kind']))


@pytest.fixture(scope='module')
def local_table(tmp_path_factory):
    """The inputs, and the table of a LocalCluster run of them."""
    folder = tmp_path_factory.mktemp('hosts')
    inputs = folder / 'in'
    inputs.mkdir()
    (inputs / 'shipped.csv').write_bytes(FOREHAND_CSV.read_bytes())
    write_noisy_swing(inputs / 'noisy.csv', seed=3)
    (inputs / 'bad.csv').write_text('not a swing\n')
    near = folder / 'near'
    local = subprocess.run([str(BIN / 'swing-arm'), 'batch', str(inputs / '*.csv'), '--out',
                            str(near), '--workers', '2', '--no-figures'], capture_output=True,
                           text=True, timeout=TIMEOUT)
    assert local.returncode == 1, local.stdout + local.stderr
    rows = _table(near)
    assert [r['status'] for r in rows] == ['failed', 'ok', 'ok']
    return inputs, rows


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


@pytest.mark.slow
def test_the_two_command_local_cluster_shares_the_directory(local_table, tmp_path):
    """``dask scheduler --host 127.0.0.1`` and ``dask worker tcp://127.0.0.1:PORT`` (as
    docs/batch.md shows): the workers see the files, so the results are written in place."""
    inputs, near_rows = local_table
    address = f'tcp://127.0.0.1:{_free_port()}'
    logs = {name: tmp_path / f'{name}.log' for name in ('scheduler', 'worker')}
    procs = []
    try:
        with open(logs['scheduler'], 'wb') as log:
            procs.append(subprocess.Popen(
                [str(BIN / 'dask'), 'scheduler', '--host', '127.0.0.1', '--port',
                 address.rsplit(':', 1)[1], '--no-dashboard'], stdout=log,
                stderr=subprocess.STDOUT))
        with open(logs['worker'], 'wb') as log:
            procs.append(subprocess.Popen(
                [str(BIN / 'dask'), 'worker', address, '--nthreads', '1', '--no-dashboard'],
                stdout=log, stderr=subprocess.STDOUT))
        _wait(lambda: 'Registered to' in logs['worker'].read_text(), 'a worker', procs[1],
              logs['worker'])
        out = tmp_path / 'out'
        run = subprocess.run([str(BIN / 'swing-arm'), 'batch', str(inputs / '*.csv'), '--out',
                              str(out), '--scheduler', address, '--no-figures'],
                             capture_output=True, text=True, timeout=TIMEOUT)
        assert run.returncode == 1, run.stdout + run.stderr
        assert 'written in place by the workers' in run.stdout, run.stdout
        assert _table(out) == near_rows
    finally:
        for proc in procs:
            proc.send_signal(signal.SIGTERM)
        for proc in procs:
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(10)


@pytest.mark.slow
def test_a_batch_across_two_hosts_equals_the_local_run(two_hosts, local_table, tmp_path):
    names, procs = two_hosts
    inputs, near_rows = local_table
    logs = {name: tmp_path / f'{name}.log' for name in ('scheduler', 'workers')}
    address = f'tcp://{SUBNET}.1:8786'
    with open(logs['scheduler'], 'wb') as log:
        procs.append(subprocess.Popen(
            ['ip', 'netns', 'exec', names['head'], str(BIN / 'dask'), 'scheduler', '--host',
             f'{SUBNET}.1', '--port', '8786', '--no-dashboard'], stdout=log,
            stderr=subprocess.STDOUT))
    # The workers' host sees none of this test's files: a tmpfs over their directories.
    hidden = f'{inputs.parent} {tmp_path}'
    with open(logs['workers'], 'wb') as log:
        procs.append(subprocess.Popen(
            ['ip', 'netns', 'exec', names['node'], 'unshare', '--mount', '--propagation',
             'private', 'sh', '-c', 'for d in $0; do mount -t tmpfs tmpfs "$d"; done && '
             'exec "$@"', hidden,
             str(BIN / 'dask'), 'worker', address, '--nworkers', '2', '--nthreads', '1',
             '--host', f'{SUBNET}.2', '--no-dashboard'], stdout=log, stderr=subprocess.STDOUT))
    _wait(lambda: logs['workers'].read_text().count('Registered to') >= 2, 'two workers',
          procs[1], logs['workers'])

    far = tmp_path / 'far'
    run = subprocess.run(['ip', 'netns', 'exec', names['head'], str(BIN / 'swing-arm'),
                          'batch', str(inputs / '*.csv'), '--out', str(far), '--scheduler',
                          address, '--no-figures'], capture_output=True, text=True,
                         timeout=TIMEOUT)
    assert run.returncode == 1, run.stdout + run.stderr  # bad.csv
    assert f'scheduler {address}: 2 workers' in run.stdout
    assert 'sent back as bytes' in run.stdout, run.stdout
    assert (far / 'trials' / 'noisy' / 'bag' / 'metadata.yaml').is_file()
    assert _table(far) == near_rows
