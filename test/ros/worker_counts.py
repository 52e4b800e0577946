#!/usr/bin/env python3
"""The same seed with one and with three simulators gives the same archive, equal to eqd_run's."""
import os
import sys
import unittest

import rospy
import rostest

from extract_qd.msg import WorkerStatus

import eqd_test_support as support


class WorkerCounts(unittest.TestCase):

    def test_one_and_three_workers_match_eqd_run(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        generations = int(support.private_param('generations'))
        beats = {ns: support.TopicLog('/%s/worker_status' % ns, WorkerStatus) for ns in ('one_worker', 'three_workers')}
        for ns in ('one_worker', 'three_workers'):
            summary = support.wait_for_summary(os.path.join(out, ns), 40)
            self.assertEqual(summary['generations'], generations)
            self.assertEqual(summary['seed'], seed)

        # Every simulator of each namespace did part of the work (heartbeats go on after the run).
        def workers_with_jobs(ns):
            done = {}
            for b in beats[ns].messages():
                done[b.worker_id] = max(done.get(b.worker_id, 0), b.jobs_done)
            return {w: n for w, n in done.items() if n > 0}
        expected = {'one_worker': {'/one_worker/simulator_1'},
                    'three_workers': {'/three_workers/simulator_%d' % i for i in (1, 2, 3)}}
        for ns, workers in expected.items():
            support.wait_for(lambda: set(workers_with_jobs(ns)) == workers, 10,
                             'heartbeats with jobs_done > 0 from each of %s' % sorted(workers))
        rospy.loginfo('jobs per worker: %s', {ns: workers_with_jobs(ns) for ns in expected})

        reference = support.reference_run(os.path.join(out, 'eqd_run'), seed, generations)
        for name in ('archive.csv', 'corrected_archive.csv'):
            support.assert_same_file(self, os.path.join(reference, name), os.path.join(out, 'one_worker', name))
            support.assert_same_file(self, os.path.join(reference, name), os.path.join(out, 'three_workers', name))
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('worker_counts_test')
    rostest.rosrun('extract_qd', 'worker_counts', WorkerCounts, sys.argv)
