#!/usr/bin/env python3
"""MuJoCo errors fail their jobs only (see poisoned_simulator.test)."""
import csv
import json
import os
import subprocess
import sys
import unittest

import rosnode
import rospy
import rostest

import eqd_test_support as support

OVERLAY = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'poison_walker.yaml')


class PoisonedSimulator(unittest.TestCase):

    def test_mujoco_errors_fail_jobs_not_simulators(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        summary = support.wait_for_summary(out, 100)
        ns = rospy.get_namespace().rstrip('/')
        sims = [ns + '/simulator_1', ns + '/simulator_2']
        for sim in sims:
            self.assertTrue(rosnode.rosnode_ping(sim, max_count=1), '%s died' % sim)
        with open(os.path.join(out, 'workers.json')) as f:
            workers = {w['name']: w for w in json.load(f)['workers']}
        failures = sum(workers[s]['failures'] for s in sims)
        rospy.loginfo('failures reported: %s', {s: workers[s]['failures'] for s in sims})
        self.assertGreater(failures, 0, 'no genotype was poisoned: the test proves nothing')
        for s in sims:
            self.assertEqual(workers[s]['state'], 'active')
            self.assertEqual(workers[s]['false_failures'], 0)
        # Offspring were dropped for their failures: fewer than planned in some generation.
        rows = support.csv_rows(os.path.join(out, 'metrics.csv'))
        self.assertTrue(any(int(r['offspring']) < summary['offspring_per_generation'] for r in rows[1:]) or
                        int(rows[0]['offspring']) < 32 // summary['samples_per_offspring'])
        reference = support.reference_run(os.path.join(out, 'eqd_run'), seed, summary['generations'], task='walker',
                                          algorithm='eme', extra=['--config', OVERLAY, '--reevaluations', '2'])
        support.assert_same_file(self, os.path.join(reference, 'archive.csv'), os.path.join(out, 'archive.csv'))
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('poisoned_simulator_test')
    rostest.rosrun('extract_qd', 'poisoned_simulator', PoisonedSimulator, sys.argv)
