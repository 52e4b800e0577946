#!/usr/bin/env python3
"""Sequential Adapt-ME through ROS equals eqd_run, and its bag (many rounds per generation) replays to it."""
import os
import subprocess
import sys
import unittest

import rospy
import rostest

import eqd_test_support as support


class SequentialAdaptMe(unittest.TestCase):

    def test_ros_equals_eqd_run_and_the_bag_replays(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        generations = int(support.private_param('generations'))
        sampling_size = int(support.private_param('sampling_size'))
        summary = support.wait_for_summary(out, 100)
        self.assertEqual(summary['generations'], generations)
        self.assertEqual(summary['algorithm'], 'adapt_me')
        # More jobs than generations: the generations ran in rounds.
        self.assertLessEqual(summary['evaluations'], generations * sampling_size)
        reference = support.reference_run(os.path.join(out, 'eqd_run'), seed, generations,
                                          task='arm_descriptor_noise', algorithm='adapt_me',
                                          extra=['--sampling-size', str(sampling_size)])
        for name in ('archive.csv', 'corrected_archive.csv'):
            support.assert_same_file(self, os.path.join(reference, name), os.path.join(out, name))
        bag = os.path.join(out, 'evaluations.bag')
        support.wait_for(lambda: os.path.exists(bag), 10, 'the recorded bag')
        proc = subprocess.run([support.find_executable('eqd_replay'), bag, '--output', os.path.join(out, 'replay')],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=60)
        self.assertEqual(proc.returncode, 0, proc.stdout)
        self.assertIn('replayed %d generations' % generations, proc.stdout)
        support.assert_same_file(self, os.path.join(out, 'archive.csv'), os.path.join(out, 'replay', 'archive.csv'))
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('sequential_adapt_me_test')
    rostest.rosrun('extract_qd', 'sequential_adapt_me', SequentialAdaptMe, sys.argv)
