#!/usr/bin/env python3
"""run_experiment exits with the optimizer's status, and progress reaches roslaunch's log live.

Each case runs experiment.launch through scripts/run_experiment with a master of its own
(roslaunch -p PORT), its output going to a file, as a script or a campaign would run it:

* a short run: exit 0, status.json "ok";
* a configuration the optimizer refuses (as on a grid whose extraction exceeds S): roslaunch itself
  exits 0, run_experiment exits 2 with the optimizer's reason;
* a long run whose optimizer is killed (SIGKILL) mid-run: run_experiment exits 1 and says so;
  before the kill, its progress lines are already in the log file (stdout line-buffered)."""
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import unittest

import rospkg
import rospy
import rostest

import eqd_test_support as support


def free_port():
    s = socket.socket()
    s.bind(('localhost', 0))
    port = s.getsockname()[1]
    s.close()
    return port


def descendants(pid):
    """Process ids under `pid` (children, grandchildren, ...), from /proc."""
    children = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open('/proc/%s/stat' % entry) as f:
                ppid = int(f.read().rsplit(')', 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def cmdline(pid):
    try:
        with open('/proc/%d/cmdline' % pid, 'rb') as f:
            return f.read().replace(b'\0', b' ').decode(errors='replace')
    except OSError:
        return ''


class RunStatus(unittest.TestCase):

    def setUp(self):
        self.out = support.private_param('output_dir')
        os.makedirs(self.out, exist_ok=True)
        self.launcher = os.path.join(rospkg.RosPack().get_path('extract_qd'), 'scripts', 'run_experiment')

    def launch(self, name, args):
        port = free_port()
        env = dict(os.environ)
        env['ROS_MASTER_URI'] = 'http://localhost:%d' % port
        env['ROS_LOG_DIR'] = os.path.join(self.out, name, 'ros_log')
        env.pop('ROS_NAMESPACE', None)
        os.makedirs(os.path.join(self.out, name), exist_ok=True)
        log_path = os.path.join(self.out, name, 'launch.log')
        log = open(log_path, 'w')
        proc = subprocess.Popen(['/usr/bin/python3', self.launcher, '-p', str(port), 'workers:=2', 'image_every:=0',
                                 'output_dir:=' + os.path.join(self.out, name)] + args,
                                env=env, stdout=log, stderr=subprocess.STDOUT)
        return proc, log, log_path

    def text(self, path):
        with open(path, errors='replace') as f:
            return f.read()

    def status(self, name):
        with open(os.path.join(self.out, name, 'status.json')) as f:
            return json.load(f)

    def test_1_a_good_run_exits_0(self):
        proc, log, path = self.launch('good', ['generations:=20', 'seed:=1'])
        self.assertEqual(proc.wait(120), 0, self.text(path)[-2000:])
        log.close()
        self.assertEqual(self.status('good')['status'], 'ok')
        self.assertIn('the run finished', self.text(path))

    def test_2_a_refused_configuration_exits_2(self):
        # Archive-Sampling extracts the whole 256 x 2 container: S = 256 cannot hold it.
        proc, log, path = self.launch('refused', ['algorithm:=as', 'sampling_size:=256'])
        self.assertEqual(proc.wait(120), 2, self.text(path)[-2000:])
        log.close()
        status = self.status('refused')
        self.assertEqual(status['status'], 'failed')
        self.assertEqual(status['exit_code'], 2)
        self.assertIn('budget cannot be met', status['reason'])
        self.assertIn('budget cannot be met', self.text(path))

    def test_3_a_killed_optimizer_exits_1_and_its_progress_was_visible(self):
        proc, log, path = self.launch('killed', ['generations:=1000000', 'seed:=2'])
        self.addCleanup(lambda: proc.poll() is None and proc.kill())
        # Progress lines reach the file while the optimizer runs (it prints one every 2 s).
        support.wait_for(lambda: re.search(r'gen \d+/1000000', self.text(path)) or proc.poll() is not None, 30,
                         'a progress line in %s while the run goes on' % path, poll=0.1)
        self.assertIsNone(proc.poll(), self.text(path)[-2000:])
        self.assertEqual(self.status('killed')['status'], 'running')
        optimizers = [p for p in descendants(proc.pid) if 'optimizer_node' in cmdline(p)]
        self.assertEqual(len(optimizers), 1, [cmdline(p) for p in descendants(proc.pid)])
        os.kill(optimizers[0], signal.SIGKILL)
        self.assertEqual(proc.wait(60), 1, self.text(path)[-2000:])
        log.close()
        self.assertIn('died during the run', self.text(path))
        support.remove_output(self.out)


if __name__ == '__main__':
    rospy.init_node('run_status_test')
    rostest.rosrun('extract_qd', 'run_status', RunStatus, sys.argv)
