"""Domain leases are exclusive within a process, across processes and survive crashes; the
Fast DDS profiles give shared memory a health check a stalled process survives."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from glider_ros.isolation import (
    LOCK_DIR_ENV,
    LOOPBACK_RANGE,
    PROFILES_ENV,
    DomainLease,
    DomainLeaseError,
    default_profile,
    default_profile_env,
    isolated_env,
    loopback_profile,
    shm_profile,
    start_process,
)

HOLDER = '''
import sys
from glider_ros.isolation import DomainLease
with DomainLease(timeout=0.0, candidates=[int(sys.argv[1])]) as lease:
    print(lease.domain_id, flush=True)
    sys.stdin.read()
'''


@pytest.fixture
def private_locks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Lock files in a directory of this test only, so real leases are not touched."""
    monkeypatch.setenv(LOCK_DIR_ENV, str(tmp_path))
    return tmp_path


def start_holder(domain_id: int) -> subprocess.Popen:
    """A process holding a lease on `domain_id` until its stdin closes."""
    proc = start_process([sys.executable, '-c', HOLDER, str(domain_id)], env=os.environ,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == str(domain_id)
    return proc


def test_leases_in_one_process_are_distinct(private_locks: Path) -> None:
    leases = [DomainLease(timeout=0.0, candidates=range(1, 4)) for _ in range(3)]
    ids = [lease.acquire() for lease in leases]
    assert sorted(ids) == [1, 2, 3]
    with pytest.raises(DomainLeaseError):
        DomainLease(timeout=0.0, candidates=range(1, 4)).acquire()
    leases[1].release()
    with DomainLease(timeout=0.0, candidates=range(1, 4)) as again:
        assert again.domain_id == ids[1]
    for lease in leases:
        lease.release()


def test_lease_is_exclusive_across_processes(private_locks: Path) -> None:
    holder = start_holder(7)
    try:
        with pytest.raises(DomainLeaseError):
            DomainLease(timeout=0.0, candidates=[7]).acquire()
    finally:
        holder.stdin.close()
        assert holder.wait(10) == 0
    with DomainLease(timeout=0.0, candidates=[7]) as lease:
        assert lease.domain_id == 7


def test_killed_holder_releases_its_id(private_locks: Path) -> None:
    holder = start_holder(9)
    os.killpg(holder.pid, signal.SIGKILL)  # no clean-up code runs in the holder
    assert holder.wait(10) == -signal.SIGKILL
    holder.stdin.close()
    with DomainLease(timeout=0.0, candidates=[9]) as lease:
        assert lease.domain_id == 9


def test_lease_env_is_loopback_only(private_locks: Path) -> None:
    with DomainLease(timeout=0.0, candidates=[42]) as lease:
        env = lease.env
    assert env['ROS_DOMAIN_ID'] == '42'
    assert env[PROFILES_ENV] == str(loopback_profile()) and loopback_profile().is_file()
    base = {'ROS_LOCALHOST_ONLY': '1', 'ROS_STATIC_PEERS': '10.0.0.1', 'KEEP': 'x',
            'FASTDDS_DEFAULT_PROFILES_FILE': '/x.xml', PROFILES_ENV: '/y.xml'}
    assert isolated_env(3, base) == {'KEEP': 'x', 'ROS_DOMAIN_ID': '3',
                                     PROFILES_ENV: str(loopback_profile()),
                                     'ROS_AUTOMATIC_DISCOVERY_RANGE': LOOPBACK_RANGE}
    with pytest.raises(RuntimeError):
        _ = lease.domain_id


def _shm_health_check_ms(profile: Path) -> list[int]:
    ns = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    root = ET.parse(profile).getroot()
    return [int(d.findtext('f:healthy_check_timeout_ms', '1000', ns))
            for d in root.iterfind('.//f:transport_descriptor', ns)
            if d.findtext('f:type', '', ns) == 'SHM']


def test_profiles_let_shared_memory_survive_a_stalled_process() -> None:
    """Fast DDS's 1 s health check declared a SIGSTOPped recorder's port dead; in the race of
    re-creating it, writers pushed into a port nobody read (a bag's /clock ended at the stall,
    no loss reported): both profiles wait 30 s, and each lists shared memory once."""
    for profile in (loopback_profile(), shm_profile()):
        assert _shm_health_check_ms(profile) == [30000], profile


def test_a_process_without_a_profile_gets_the_shm_profile(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert default_profile({}) == shm_profile()
    assert default_profile({'RMW_IMPLEMENTATION': 'rmw_fastrtps_dynamic_cpp'}) == shm_profile()
    assert default_profile_env({'KEEP': 'x'}) == {'KEEP': 'x', PROFILES_ENV: str(shm_profile())}
    for named in ({PROFILES_ENV: '/mine.xml'}, {'FASTDDS_DEFAULT_PROFILES_FILE': '/mine.xml'},
                  {'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'},
                  {'RMW_FASTRTPS_USE_QOS_FROM_XML': '1'}):
        assert default_profile(named) is None, named
        assert default_profile_env(named) == named
    (tmp_path / 'DEFAULT_FASTRTPS_PROFILES.xml').write_text('<dds/>')  # Fast DDS loads it
    assert default_profile({}) is None
