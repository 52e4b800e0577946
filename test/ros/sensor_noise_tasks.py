#!/usr/bin/env python3
"""The named sensor-noise tasks through ROS (two simulators each) give eqd_run's archives."""
import os
import sys
import unittest

import rospy
import rostest

import eqd_test_support as support

HERE = os.path.dirname(os.path.abspath(__file__))
RUNS = {'hexapod': 'hexapod_sensor_noise', 'walker': 'walker_sensor_noise'}


class SensorNoiseTasks(unittest.TestCase):

    def test_named_tasks_through_ros_match_eqd_run(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        for ns, task in RUNS.items():
            summary = support.wait_for_summary(os.path.join(out, ns), 120)
            self.assertEqual(summary['task'], task)
            self.assertEqual(summary['generations'], 3)
            self.assertEqual(summary['rejected_results'], 0)
            self.assertEqual(summary['corrected_with'], '2_reevaluations')
            overlay = os.path.join(HERE, '%s_sensor_noise_small.yaml' % ns)
            reference = support.reference_run(os.path.join(out, 'eqd_run_' + ns), seed, 3, task=task,
                                              extra=['--config', overlay, '--threads', '2'])
            for name in ('archive.csv', 'corrected_archive.csv'):
                support.assert_same_file(self, os.path.join(reference, name), os.path.join(out, ns, name))
            rospy.loginfo('%s: ROS archive equals eqd_run\'s (corrected QD-score %s)', task,
                          summary.get('corrected_qd_score'))
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('sensor_noise_tasks_test')
    rostest.rosrun('extract_qd', 'sensor_noise_tasks', SensorNoiseTasks, sys.argv)
