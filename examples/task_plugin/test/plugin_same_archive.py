#!/usr/bin/env python3
"""eqd_run and a ROS run load the example task plugin by name and give the same archive."""
import json
import os
import shutil
import subprocess
import sys
import time
import unittest

import rospy
import rostest
from catkin.find_in_workspaces import find_in_workspaces


def eqd_run():
    for path in find_in_workspaces(['libexec'], project='extract_qd', path='eqd_run', first_match_only=True):
        if os.access(path, os.X_OK):
            return path
    raise RuntimeError('eqd_run not found: build the workspace and source devel/setup.bash')


def read(path):
    with open(path, 'rb') as f:
        return f.read()


class PluginSameArchive(unittest.TestCase):

    def test_eqd_run_and_ros_load_the_plugin_and_agree(self):
        out = rospy.get_param('~output_dir')
        task_file = rospy.get_param('~task_file')
        seed, generations = int(rospy.get_param('~seed')), int(rospy.get_param('~generations'))
        summary_path = os.path.join(out, 'ros', 'summary.json')
        deadline = time.time() + 60
        while not os.path.isfile(summary_path) and time.time() < deadline:
            time.sleep(0.1)
        time.sleep(0.2)
        with open(summary_path) as f:
            summary = json.load(f)
        self.assertEqual(summary['task'], 'noisy_rastrigin')
        self.assertEqual(summary['generations'], generations)
        self.assertEqual(summary['corrected_with'], 'ground_truth')
        proc = subprocess.run([eqd_run(), '--task', task_file, '--algorithm', 'eme', '--seed', str(seed),
                               '--generations', str(generations), '--output', os.path.join(out, 'eqd_run'), '--quiet'],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, timeout=60)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for name in ('archive.csv', 'corrected_archive.csv'):
            ros, local = read(os.path.join(out, 'ros', name)), read(os.path.join(out, 'eqd_run', name))
            self.assertGreater(len(local.splitlines()), 20, name)
            self.assertEqual(ros, local, '%s differs between ROS and eqd_run' % name)

        # A plugin library that is not there is refused, naming the key.
        proc = subprocess.run([eqd_run(), '--task', task_file, '--algorithm', 'eme', '--generations', '1',
                               '--set', 'task.plugin=no_such_plugin', '--output', os.path.join(out, 'missing')],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, timeout=60)
        self.assertEqual(proc.returncode, 2, proc.stderr)
        self.assertIn("config key 'task.plugin': no libno_such_plugin.so", proc.stderr)
        if not os.environ.get('EQD_KEEP_TEST_OUTPUT'):
            shutil.rmtree(out, ignore_errors=True)


if __name__ == '__main__':
    rospy.init_node('plugin_same_archive_test')
    rostest.rosrun('eqd_task_plugin_example', 'plugin_same_archive', PluginSameArchive, sys.argv)
