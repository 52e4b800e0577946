#!/usr/bin/env python3
"""Shared helpers of the extract_qd rostests (test/ros/*.test).

Every test runs an experiment through ROS, waits for its outputs and compares them with the
in-process runner `eqd_run` started from here with the same seed and generation count: the ROS
path must give a byte-identical archive.csv.
"""
import json
import os
import shutil
import signal
import subprocess
import threading
import time

import rospy

PKG = 'extract_qd'
PROTOCOL_VERSION = 2  # include/extract_qd/runner/farm_messages.hpp kProtocolVersion, docs/protocol.md


def find_executable(name):
    """Path of one of the package's binaries (devel or install space), the way rosrun finds it."""
    from catkin.find_in_workspaces import find_in_workspaces
    for path in find_in_workspaces(['libexec'], project=PKG, path=name, first_match_only=True):
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    try:
        path = subprocess.check_output(['catkin_find', '--first-only', '--libexec', PKG, name],
                                       universal_newlines=True).strip()
        if path and os.access(path, os.X_OK):
            return path
    except (OSError, subprocess.CalledProcessError):
        pass
    raise RuntimeError('cannot find the %s executable %s: build the workspace and source devel/setup.bash' %
                       (PKG, name))


def package_config(*parts):
    """A file of the package's config/ folder."""
    import rospkg
    return os.path.join(rospkg.RosPack().get_path(PKG), 'config', *parts)


def private_param(name, default=None):
    value = rospy.get_param('~' + name, default)
    if value is None:
        raise RuntimeError('the test needs the private parameter ~%s' % name)
    return value


def reference_run(output, seed, generations, task='arm_fitness_noise', algorithm='eme', extra=(), timeout=120):
    """Runs eqd_run into `output` and returns the folder. Raises with its stderr when it fails."""
    if os.path.isdir(output):
        shutil.rmtree(output)
    cmd = [find_executable('eqd_run'), '--task', task, '--algorithm', algorithm, '--seed', str(seed),
           '--generations', str(generations), '--output', output, '--quiet'] + list(extra)
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True,
                          timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError('%s exited %d:\n%s%s' % (' '.join(cmd), proc.returncode, proc.stdout, proc.stderr))
    return output


def wait_for(predicate, timeout, what, poll=0.05):
    """Polls predicate() until it returns something truthy; returns it. Raises AssertionError on timeout."""
    deadline = time.time() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.time() > deadline:
            raise AssertionError('timed out after %.0f s waiting for %s' % (timeout, what))
        if rospy.is_shutdown():
            raise AssertionError('ROS shut down while waiting for %s' % what)
        time.sleep(poll)


def read_summary(output_dir):
    """summary.json as a dict once it is completely written (it is the last output file), else None."""
    try:
        with open(os.path.join(output_dir, 'summary.json')) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def wait_for_summary(output_dir, timeout):
    return wait_for(lambda: read_summary(output_dir), timeout, '%s/summary.json' % output_dir)


def read_bytes(path):
    with open(path, 'rb') as f:
        return f.read()


def first_difference(a, b):
    """A readable description of where two text files first differ."""
    la, lb = a.decode(errors='replace').splitlines(), b.decode(errors='replace').splitlines()
    for i, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            return 'line %d differs:\n  %s\n  %s' % (i + 1, x, y)
    return 'same first %d lines; %d vs %d lines' % (min(len(la), len(lb)), len(la), len(lb))


def assert_same_file(testcase, expected_path, actual_path):
    testcase.assertTrue(os.path.isfile(expected_path), '%s is missing' % expected_path)
    testcase.assertTrue(os.path.isfile(actual_path), '%s is missing' % actual_path)
    expected, actual = read_bytes(expected_path), read_bytes(actual_path)
    testcase.assertGreater(len(expected.splitlines()), 1, '%s has no data rows' % expected_path)
    if expected != actual:
        testcase.fail('%s and %s differ: %s' % (expected_path, actual_path, first_difference(expected, actual)))


def csv_rows(path):
    import csv
    with open(path) as f:
        return list(csv.DictReader(f))


class TopicLog(object):
    """Keeps every message of one topic (relative names resolve in the test node's namespace)."""

    def __init__(self, topic, msg_type, queue_size=100000):
        self._lock = threading.Lock()
        self._messages = []
        self.subscriber = rospy.Subscriber(topic, msg_type, self._callback, queue_size=queue_size)

    def _callback(self, msg):
        with self._lock:
            self._messages.append(msg)

    def messages(self):
        with self._lock:
            return list(self._messages)

    def last(self):
        with self._lock:
            return self._messages[-1] if self._messages else None


def wait_for_connections(endpoint, timeout, what):
    """Waits until a rospy Publisher or Subscriber has at least one peer."""
    wait_for(lambda: endpoint.get_num_connections() > 0, timeout, what)


def wait_for_publisher(subscriber, node_name, timeout):
    """Waits until a rospy Subscriber is connected to the publisher of one node (by node name)."""
    import rosgraph
    master = rosgraph.Master(rospy.get_name())

    def connected():
        try:
            uri = master.lookupNode(node_name)
        except Exception:  # not registered yet
            return False
        return any(getattr(c, 'endpoint_id', None) == uri for c in list(subscriber.impl.connections))
    wait_for(connected, timeout, 'a connection from %s on %s' % (node_name, subscriber.resolved_name))


class Spawned(object):
    """A node started by the test with rosrun-style remapping arguments; stopped with SIGINT."""

    def __init__(self, executable, args, log_path, env=None):
        self.log_path = log_path
        self._log = open(log_path, 'w')
        self.proc = subprocess.Popen([find_executable(executable)] + list(args), stdout=self._log,
                                     stderr=subprocess.STDOUT, env=env)

    def wait(self, timeout):
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            if self.wait(10) is None:
                self.proc.kill()
                self.proc.wait()
        self._log.close()

    def log(self):
        try:
            with open(self.log_path) as f:
                return f.read()
        except OSError:
            return ''


def spawn_node(executable, namespace, name, log_dir, params=()):
    """Starts a node of the package as `namespace/name`, its output in log_dir/name.log."""
    args = ['__ns:=' + namespace, '__name:=' + name] + ['_%s:=%s' % kv for kv in params]
    return Spawned(executable, args, os.path.join(log_dir, '%s.log' % name))


def remove_output(path):
    """Removes a test's output folder unless EQD_KEEP_TEST_OUTPUT is set (to look at it after a run)."""
    if not os.environ.get('EQD_KEEP_TEST_OUTPUT'):
        shutil.rmtree(path, ignore_errors=True)


# --- Signed traffic, as the C++ nodes encode it (include/extract_qd/runner/farm_messages.hpp); the
# encoding is the Python client's, so the tests check it against the C++ side too ---

from extract_qd.protocol import PROTOCOL_VERSION as _CLIENT_VERSION, canonical_results, canonical_status  # noqa: E402,F401
from extract_qd.protocol import request_topic as _client_request_topic  # noqa: E402

assert _CLIENT_VERSION == PROTOCOL_VERSION, 'extract_qd.protocol and the tests disagree on the protocol version'


def request_topic(worker_id):
    """A worker's own request topic, as docs/protocol.md §1 spells it (eqd::request_topic in C++)."""
    return worker_id + '/evaluation_requests'


assert _client_request_topic('/ns/w') == request_topic('/ns/w'), 'the client and the tests disagree on request topics'


def read_key(path):
    with open(path, 'rb') as f:
        return f.read().rstrip(b' \t\r\n')


def sign(key, data):
    """HMAC-SHA256 tag (bytes) of `data` under `key`; empty without a key."""
    import hashlib
    import hmac
    if not key:
        return b''
    return hmac.new(key, data, hashlib.sha256).digest()
