#!/usr/bin/env python3
"""Runs through a ROS master that is killed and started again mid-run.

The test keeps a master of its own (rosmaster on a free port; rostest's master is not touched)
and runs experiment.launch through run_experiment against it. Mid-run it kills that master and
starts a new one on the same port. The optimizer and the simulators notice, register again (a log
line each), and the run goes on over its existing connections:

* the new master knows the optimizer's publications, subscriptions and services and the
  simulators' again, and get_archive answers through it;
* a simulator started after the restart is found through the new master and gets work (not in
  the combined run);
* the run finishes, run_experiment exits 0, and archive.csv equals eqd_run's.

~combined: true adds, in the same run, a silent worker and a lying worker (farm_worker.py) with
audit_fraction, between two undisturbed runs of the same experiment; the disturbed run must finish
in under twice the undisturbed runs' mean wall time, with their archive. Times are printed (and kept in
OUTPUT/times.json)."""
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import unittest
import xmlrpc.client

import rospkg
import rospy
import rostest
from std_srvs.srv import SetBool

import eqd_test_support as support

HERE = os.path.dirname(os.path.abspath(__file__))


def free_port():
    s = socket.socket()
    s.bind(('localhost', 0))
    port = s.getsockname()[1]
    s.close()
    return port


class Master(object):
    """A rosmaster of the test's own on a fixed port."""

    def __init__(self, port, log_dir):
        self.port = port
        self.uri = 'http://localhost:%d' % port
        self.log_dir = log_dir
        self.proc = None

    def start(self, env):
        log = open(os.path.join(self.log_dir, 'master_%d.log' % int(time.time() * 1000)), 'w')
        self.proc = subprocess.Popen(['rosmaster', '--core', '-p', str(self.port)], env=env, stdout=log,
                                     stderr=subprocess.STDOUT)
        support.wait_for(lambda: self.pid() is not None, 20, 'the ROS master on port %d' % self.port, poll=0.1)
        # What roscore adds to a bare master, and roslaunch --wait waits for.
        import uuid
        xmlrpc.client.ServerProxy(self.uri).setParam('/master_restart_test', '/run_id', str(uuid.uuid1()))
        return self.pid()

    def pid(self):
        try:
            code, _, pid = xmlrpc.client.ServerProxy(self.uri).getPid('/master_restart_test')
            return pid if code == 1 else None
        except (OSError, xmlrpc.client.Error):
            return None

    def lookup_service(self, name):
        try:
            code, _, uri = xmlrpc.client.ServerProxy(self.uri).lookupService('/master_restart_test', name)
        except (OSError, xmlrpc.client.Error):
            return None
        return uri if code == 1 else None

    def state(self):
        code, _, state = xmlrpc.client.ServerProxy(self.uri).getSystemState('/master_restart_test')
        return state if code == 1 else None

    def kill(self):
        if self.proc and self.proc.poll() is None:
            self.proc.kill()  # as a crash would: no clean shutdown
            self.proc.wait()


def nodes_of(state, kind, name):
    """Nodes the master lists as publishers (0), subscribers (1) or providers (2) of `name`."""
    for entry_name, nodes in state[kind]:
        if entry_name == name:
            return set(nodes)
    return set()


class Run(object):
    """run_experiment against the test's master, its output in a log file we can read live."""

    def __init__(self, out, env, args):
        self.out = out
        os.makedirs(out, exist_ok=True)
        self.log_path = os.path.join(out, 'launch.log')
        self.log = open(self.log_path, 'w')
        launcher = os.path.join(rospkg.RosPack().get_path('extract_qd'), 'scripts', 'run_experiment')
        self.started = time.time()
        self.proc = subprocess.Popen(['/usr/bin/python3', launcher, '--wait'] + args + ['output_dir:=' + out], env=env,
                                     stdout=self.log, stderr=subprocess.STDOUT)
        self.finished = None

    def text(self):
        with open(self.log_path, errors='replace') as f:
            return f.read()

    def generation(self):
        done = [int(g) for g in re.findall(r'gen (\d+)/\d+', self.text())]
        return max(done) if done else 0

    def wait(self, timeout):
        try:
            code = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.send_signal(signal.SIGINT)
            self.proc.wait(20)
            raise AssertionError('the run did not finish within %.0f s:\n%s' % (timeout, self.text()[-3000:]))
        self.finished = time.time()
        self.log.close()
        return code

    def seconds(self):
        return self.finished - self.started


class MasterRestart(unittest.TestCase):

    def setUp(self):
        self.out = support.private_param('output_dir')
        os.makedirs(self.out, exist_ok=True)
        self.seed = int(support.private_param('seed'))
        self.generations = int(support.private_param('generations'))
        self.master = Master(free_port(), self.out)
        self.env = dict(os.environ)
        self.env['ROS_MASTER_URI'] = self.master.uri
        self.env['ROS_LOG_DIR'] = os.path.join(self.out, 'ros_log')
        self.env.pop('ROS_NAMESPACE', None)
        self.env['PATH'] = '/usr/bin:/bin:' + self.env.get('PATH', '')
        self.spawned = []
        self.addCleanup(self.cleanup)

    def cleanup(self):
        for p, log in self.spawned:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
            log.close()
        self.master.kill()

    def spawn(self, name, cmd):
        log = open(os.path.join(self.out, name + '.log'), 'w')
        p = subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT)
        self.spawned.append((p, log))
        return p

    def args(self, workers, extra=()):
        return ['task:=arm_fitness_noise', 'algorithm:=eme', 'workers:=2', 'seed:=%d' % self.seed,
                'generations:=%d' % self.generations, 'min_workers:=%d' % workers, 'exit_when_done:=true',
                'image_every:=0'] + list(extra)

    def pause_service(self):
        """The optimizer's pause service over a persistent connection, opened through the master
        now: it keeps working while the master is away (the test node's own master is rostest's)."""
        support.wait_for(lambda: self.master.lookup_service('/pause'), 30, 'the pause service', poll=0.1)
        uri = self.master.lookup_service('/pause')
        pause = rospy.ServiceProxy('/pause', SetBool, persistent=True)
        pause._get_service_uri = lambda request: uri  # instead of asking the test node's master
        pause(False)  # connects; resuming a run that is not paused changes nothing
        return pause

    def restart_master_mid_run(self, run, at_generation):
        late_simulator = not rospy.get_param('~combined', False)
        pause = self.pause_service() if late_simulator else None
        support.wait_for(lambda: run.generation() >= at_generation or run.proc.poll() is not None, 60,
                         'generation %d' % at_generation, poll=0.05)
        self.assertIsNone(run.proc.poll(), 'the run ended before the master could be restarted')
        old = self.master.pid()
        self.master.kill()
        killed = time.time()
        time.sleep(1.0)
        new = self.master.start(self.env)
        rospy.loginfo('the new master answers %.1f s after the old one was killed', time.time() - killed)
        rospy.loginfo('restarted the ROS master at generation %d: pid %s -> %s', run.generation(), old, new)
        self.assertNotEqual(old, new)
        # A simulator started now finds the optimizer through the new master (not in the combined
        # run, whose times compare with an undisturbed run of two simulators). Started before the
        # registration check: on a loaded machine that check takes seconds, long enough for the
        # run to end before a simulator started after it got any work.
        if late_simulator:
            # Held until the late simulator is connected: a fast machine would finish the run first.
            answer = pause(True)
            self.assertTrue(answer.success, answer.message)
            rospy.loginfo('paused for the late simulator: %s', answer.message)
            self.spawn('simulator_3', [support.find_executable('simulator_node'), '__name:=simulator_3'])
        # Every node of the run registers again with the new master.
        def registered():
            state = self.master.state()
            return state and {'/optimizer'} <= nodes_of(state, 2, '/get_archive') and \
                {'/simulator_1', '/simulator_2'} <= nodes_of(state, 0, '/evaluation_results') and \
                {'/optimizer'} <= nodes_of(state, 1, '/evaluation_results') and \
                all(w in nodes_of(state, 1, w + '/evaluation_requests') for w in ('/simulator_1', '/simulator_2')) and \
                {'/optimizer'} <= nodes_of(state, 0, '/simulator_1/evaluation_requests')
        begin = time.time()
        support.wait_for(registered, 20, 'the run\'s nodes registered with the new master', poll=0.1)
        rospy.loginfo('the run\'s nodes registered with the new master %.1f s after it started', time.time() - begin)
        self.assertIn('the ROS master restarted', run.text())
        self.assertIsNone(run.proc.poll(), 'the run ended before its nodes were checked with the new master')
        # Services answer through the new master.
        proc = subprocess.run(['rosservice', 'call', '/get_archive', 'full_depth: false'], env=self.env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=30)
        self.assertEqual(proc.returncode, 0, proc.stdout)
        self.assertIn('generation:', proc.stdout)
        rospy.loginfo('get_archive answered through the new master %.1f s after it started (generation %d)',
                      time.time() - begin, run.generation())
        if late_simulator:
            def connected():
                state = self.master.state()
                topic = '/simulator_3/evaluation_requests'
                return state and {'/optimizer'} <= nodes_of(state, 0, topic) and {'/simulator_3'} <= nodes_of(state, 1, topic)
            support.wait_for(connected, 30, 'the late simulator\'s request topic', poll=0.1)
            time.sleep(2.0)  # a few of its heartbeats (2 Hz), so that the optimizer counts it
            answer = pause(False)
            self.assertTrue(answer.success, answer.message)
            rospy.loginfo('resumed: %s', answer.message)
        return old, new

    def test_run_through_a_master_restart(self):
        combined = rospy.get_param('~combined', False)
        times = {}
        extra = ['audit_fraction:=0.05'] if combined else []
        if not combined:
            # The optimizer notices the new master seconds after the simulators, so the late
            # simulator has registered its results topic before the optimizer registers again: it
            # must still be connected (the master announces only publishers that register later).
            overlay = os.path.join(self.out, 'slow_master_check.yaml')
            with open(overlay, 'w') as f:
                f.write('master_check_period: 4.0\n')
            extra.append('config:=' + overlay)
        self.master.start(self.env)
        if combined:
            calm = Run(os.path.join(self.out, 'undisturbed'), self.env, self.args(2, extra))
            self.assertEqual(calm.wait(240), 0, calm.text()[-3000:])
            times['undisturbed_s'] = calm.seconds()
        run = Run(os.path.join(self.out, 'disturbed' if combined else 'run'), self.env,
                  self.args(4 if combined else 2, extra))
        if combined:
            for name, behaviour in (('silent', 'silent'), ('liar', 'liar')):
                self.spawn(name, ['/usr/bin/python3', os.path.join(HERE, 'farm_worker.py'), '__name:=' + name,
                                  '_behaviour:=' + behaviour])
        self.restart_master_mid_run(run, self.generations // 10)
        code = run.wait(240)
        self.assertEqual(code, 0, run.text()[-3000:])
        times['disturbed_s' if combined else 'run_s'] = run.seconds()
        with open(os.path.join(run.out, 'workers.json')) as f:
            workers = {w['name']: w for w in json.load(f)['workers']}
        if not combined:
            self.assertGreater(workers.get('/simulator_3', {}).get('results_accepted', 0), 0,
                               'the simulator started after the restart got no work: %s' % workers.get('/simulator_3'))
        reference = support.reference_run(os.path.join(self.out, 'eqd_run'), self.seed, self.generations)
        support.assert_same_file(self, os.path.join(reference, 'archive.csv'), os.path.join(run.out, 'archive.csv'))
        if combined:
            # The undisturbed run once more, after: the machine's load drifts, so the disturbed run
            # is compared with the mean of one undisturbed run before it and one after.
            for p, log in self.spawned:
                if p.poll() is None:
                    p.send_signal(signal.SIGINT)
                    p.wait(20)
            calm_after = Run(os.path.join(self.out, 'undisturbed_after'), self.env, self.args(2, extra))
            self.assertEqual(calm_after.wait(240), 0, calm_after.text()[-3000:])
            times['undisturbed_before_s'] = times['undisturbed_s']
            times['undisturbed_after_s'] = calm_after.seconds()
            times['undisturbed_s'] = 0.5 * (times['undisturbed_before_s'] + times['undisturbed_after_s'])
            support.assert_same_file(self, os.path.join(self.out, 'undisturbed_after', 'archive.csv'),
                                     os.path.join(run.out, 'archive.csv'))
            self.assertEqual(workers['/silent']['state'], 'quarantined')
            self.assertEqual(workers['/liar']['state'], 'banned')
            support.assert_same_file(self, os.path.join(self.out, 'undisturbed', 'archive.csv'),
                                     os.path.join(run.out, 'archive.csv'))
            for name in ('undisturbed', 'disturbed'):
                with open(os.path.join(self.out, name, 'summary.json')) as f:
                    times[name + '_optimisation_s'] = json.load(f)['optimisation_s']
            rospy.loginfo('times: %s', times)
            print('master_restart times: %s' % json.dumps(times))
            self.assertLess(times['disturbed_s'], 2.0 * times['undisturbed_s'], times)
        with open(os.path.join(self.out, 'times.json'), 'w') as f:
            json.dump(times, f)
        if not os.environ.get('EQD_KEEP_TEST_OUTPUT'):
            support.remove_output(self.out)


if __name__ == '__main__':
    rospy.init_node('master_restart_test')
    rostest.rosrun('extract_qd', 'master_restart', MasterRestart, sys.argv)
