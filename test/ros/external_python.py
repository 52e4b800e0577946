#!/usr/bin/env python3
"""An external task served only by Python evaluators: one and two evaluators, same seed, same
archive and corrected archive; every evaluator did part of the work; eqd_run refuses the task."""
import json
import os
import subprocess
import sys
import unittest

import rospy
import rostest

import eqd_test_support as support


class ExternalPython(unittest.TestCase):

    def test_one_and_two_python_evaluators_give_the_same_archive(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        generations = int(support.private_param('generations'))
        for ns in ('one_evaluator', 'two_evaluators'):
            summary = support.wait_for_summary(os.path.join(out, ns), 90)
            self.assertEqual(summary['task'], 'numpy_arm')
            self.assertEqual(summary['seed'], seed)
            self.assertEqual(summary['generations'], generations)
            self.assertEqual(summary['corrected_with'], '4_reevaluations')
            self.assertEqual(summary['rejected_results'], 0)
            self.assertGreater(summary['illusory_coverage'], 0.2)
            self.assertGreater(summary['corrected_coverage'], 0.1)
            with open(os.path.join(out, ns, 'workers.json')) as f:
                workers = json.load(f)['workers']
            expected = {'/%s/evaluator_%d' % (ns, i) for i in range(1, 3 if ns == 'two_evaluators' else 2)}
            self.assertEqual({w['name'] for w in workers if w['results_accepted'] > 0}, expected)
            self.assertEqual(sum(w['failures'] for w in workers), 0)
        for name in ('archive.csv', 'corrected_archive.csv'):
            support.assert_same_file(self, os.path.join(out, 'one_evaluator', name),
                                     os.path.join(out, 'two_evaluators', name))

        # eqd_run has no evaluator in process for an external task: exit 2 and why.
        proc = subprocess.run([support.find_executable('eqd_run'), '--task', 'numpy_arm', '--algorithm', 'eme',
                               '--generations', '1', '--output', os.path.join(out, 'eqd_run')],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, timeout=60)
        self.assertEqual(proc.returncode, 2, proc.stderr)
        self.assertIn("task 'numpy_arm' is external", proc.stderr)
        self.assertIn('eqd_run has no evaluator for it', proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, 'eqd_run', 'summary.json')))
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('external_python_test')
    rostest.rosrun('extract_qd', 'external_python', ExternalPython, sys.argv)
