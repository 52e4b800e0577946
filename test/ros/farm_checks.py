#!/usr/bin/env python3
"""Checks of one farm rostest (silent_worker, lying_worker, signed_farm, replay_bad_status): a run
with two real simulators and one misbehaving worker (farm_worker.py, started here once this test
listens, so it is there from the first generation) completes with eqd_run's archive, and the
optimizer dealt with the misbehaving worker as expected.

Parameters: ~output_dir, ~seed, ~generations; ~misbehaving (its node name) and its ~behaviour
(from the test's name if absent); ~expect: quarantined | banned; ~max_optimisation_s (optional);
~no_work_for (optional: a node started here too, which must get no request); ~replay: replay the
bag with eqd_replay (with ~replay_key as --key-file when set) to the live archive."""
import json
import os
import subprocess
import sys
import threading
import unittest

import rospy
import rostest

from rosgraph_msgs.msg import Log
from extract_qd.msg import EvaluationRequest, GenerationStats

import eqd_test_support as support

HERE = os.path.dirname(os.path.abspath(__file__))
BEHAVIOURS = {'silent': 'silent', 'liar': 'liar', 'insider': 'liar', 'bad_status': 'bad_status', 'forger': 'forger'}


class Warnings(object):
    """The optimizer's warnings on /rosout."""

    def __init__(self, node):
        self.node = node
        self.lock = threading.Lock()
        self.lines = []
        self.sub = rospy.Subscriber('/rosout', Log, self.on_log, queue_size=100000)

    def on_log(self, msg):
        if msg.name == self.node and msg.level >= Log.WARN:
            with self.lock:
                self.lines.append(msg.msg)

    def has(self, *fragments):
        with self.lock:
            return any(all(f in line for f in fragments) for line in self.lines)


class FarmChecks(unittest.TestCase):

    def test_farm(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        generations = int(support.private_param('generations'))
        bad = support.private_param('misbehaving')
        expect = support.private_param('expect')
        key = rospy.get_param('~replay_key', '')
        ns = rospy.get_namespace().rstrip('/')
        bad_name = ns + '/' + bad
        os.makedirs(out, exist_ok=True)

        stats = support.TopicLog('generation_stats', GenerationStats)
        requests = support.TopicLog('evaluation_requests', EvaluationRequest)
        warnings = Warnings(ns + '/optimizer')
        support.wait_for_publisher(warnings.sub, ns + '/optimizer', 30)
        support.wait_for_connections(stats.subscriber, 30, 'a connection to generation_stats')
        support.wait_for_connections(requests.subscriber, 30, 'a connection to evaluation_requests')
        # The optimizer waits for three workers: the misbehaving one starts now that we listen. A
        # node that gets no work starts first, and is refused before the run starts, so that it
        # hears the run's first batches (a run of a few tenths of a second would be over first).
        spawned = []

        def spawn(name):
            params = ['__ns:=' + ns, '__name:=' + name, '_behaviour:=' + BEHAVIOURS[name]]
            if name == 'insider' and key:
                params.append('_key_file:=' + key)
            log = open(os.path.join(out, name + '.log'), 'w')
            spawned.append((subprocess.Popen(['/usr/bin/python3', os.path.join(HERE, 'farm_worker.py')] + params,
                                             stdout=log, stderr=subprocess.STDOUT), log))
        self.addCleanup(lambda: [(p.terminate(), p.wait(), f.close()) for p, f in spawned])
        if rospy.has_param('~no_work_for'):
            stranger = ns + '/' + rospy.get_param('~no_work_for')
            spawn(rospy.get_param('~no_work_for'))
            support.wait_for(lambda: warnings.has('ignoring worker ' + stranger), 30,
                             'the optimizer to refuse %s before the run starts' % stranger)
        spawn(bad)

        summary = support.wait_for_summary(out, 70)
        self.assertEqual(summary['generations'], generations)
        support.wait_for(lambda: stats.last() is not None and stats.last().generation == generations - 1, 10,
                         'the last generation_stats')
        final = stats.last()
        with open(os.path.join(out, 'workers.json')) as f:
            workers = {w['name']: w for w in json.load(f)['workers']}
        with open(os.path.join(out, 'status.json')) as f:
            self.assertEqual(json.load(f)['status'], 'ok')
        rospy.loginfo('%s: %s; stats: live %d, quarantined %d, banned %d, late %d, audited %d, mismatches %d, '
                      'rejected %d, resent %d; optimisation %.2f s', bad_name, workers.get(bad_name),
                      final.live_workers, final.quarantined_workers, final.banned_workers, final.late_batches,
                      final.audited_jobs, final.audit_mismatches, final.rejected_results, final.resent_jobs,
                      summary['optimisation_s'])
        self.assertIn(bad_name, workers, 'workers.json does not know %s' % bad_name)
        self.assertEqual(workers[bad_name]['state'], expect)
        self.assertEqual(final.live_workers, 2)
        if expect == 'quarantined':
            self.assertEqual(final.quarantined_workers, 1)
            support.wait_for(lambda: warnings.has('quarantined worker ' + bad_name), 5,
                             'a warning that %s was quarantined' % bad_name)
        else:
            self.assertEqual(final.banned_workers, 1)
            self.assertGreater(final.audit_mismatches, 0)
            self.assertGreater(final.audited_jobs, 0)
            self.assertGreater(final.copy_evaluations, 0)
            support.wait_for(lambda: warnings.has('banned worker ' + bad_name), 5,
                             'a warning that %s was banned' % bad_name)
        if rospy.has_param('~no_work_for'):
            stranger = ns + '/' + rospy.get_param('~no_work_for')
            sent_to = [r.batch_id for r in requests.messages() if r.worker_id == stranger]
            self.assertEqual(sent_to, [], 'the optimizer sent batches to %s, which has no key' % stranger)
            self.assertTrue(all(len(r.signature) == 32 for r in requests.messages()), 'an unsigned request')
            support.wait_for(lambda: warnings.has('ignoring worker ' + stranger, 'unsigned'), 5,
                             'a warning that %s gets no work' % stranger)
            self.assertTrue(warnings.has('(unsigned)') and warnings.has('(bad_signature)'),
                            'no warning about forged results')
            self.assertGreater(final.rejected_results, 0)
        if rospy.has_param('~max_optimisation_s'):
            self.assertLess(summary['optimisation_s'], float(rospy.get_param('~max_optimisation_s')))

        reference = support.reference_run(os.path.join(out, 'eqd_run'), seed, generations)
        support.assert_same_file(self, os.path.join(reference, 'archive.csv'), os.path.join(out, 'archive.csv'))
        support.assert_same_file(self, os.path.join(reference, 'corrected_archive.csv'),
                                 os.path.join(out, 'corrected_archive.csv'))
        if rospy.get_param('~replay', False) or key:
            cmd = [support.find_executable('eqd_replay'), os.path.join(out, 'evaluations.bag'), '--output',
                   os.path.join(out, 'replay')] + (['--key-file', key] if key else [])
            proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                                  timeout=60)
            self.assertEqual(proc.returncode, 0, proc.stdout)
            support.assert_same_file(self, os.path.join(out, 'archive.csv'), os.path.join(out, 'replay', 'archive.csv'))
            if key:  # the wrong key is refused with a clear error
                wrong = os.path.join(out, 'wrong_key.txt')
                with open(wrong, 'w') as f:
                    f.write('this is not the key of the run\n')
                proc = subprocess.run(cmd[:-1] + [wrong], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                      universal_newlines=True, timeout=60)
                self.assertNotEqual(proc.returncode, 0, proc.stdout)
                self.assertIn('does not verify', proc.stdout)
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('farm_checks')
    rostest.rosrun('extract_qd', 'farm_checks', FarmChecks, sys.argv)
