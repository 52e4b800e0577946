#!/usr/bin/env python3
"""Resuming from a checkpoint reproduces the uninterrupted run: run A (G/2 generations,
checkpoint at G/2) writes run_a/checkpoint.eqd; a second optimizer started by this test in
namespace /run_b, configured through rosparam from the same YAML files as experiment.launch,
resumes from it to G generations with a simulator of its own; its archive.csv equals eqd_run's
G-generation one, and its metrics.csv starts with A's history."""
import os
import sys
import unittest

import rosparam
import rospy
import rostest

import eqd_test_support as support


class CheckpointResume(unittest.TestCase):

    def test_resume_gives_the_uninterrupted_archive(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        generations = int(support.private_param('generations'))
        half = int(support.private_param('half'))
        out_a, out_b = os.path.join(out, 'run_a'), os.path.join(out, 'run_b')
        checkpoint = os.path.join(out_a, 'checkpoint.eqd')

        summary_a = support.wait_for_summary(out_a, 30)
        self.assertEqual(summary_a['generations'], half)
        self.assertTrue(os.path.isfile(checkpoint), 'run A wrote no checkpoint at generation %d' % half)

        # A second optimizer, its private parameters loaded the way experiment.launch loads them.
        node = '/run_b/optimizer'
        for name in ('run_defaults.yaml', 'algorithms/eme.yaml', 'tasks/arm_fitness_noise.yaml'):
            for params, ns in rosparam.load_file(support.package_config(*name.split('/')), default_namespace=node):
                rosparam.upload_params(ns, params)
        rospy.set_param(node + '/run/seed', seed)
        rospy.set_param(node + '/run/generations', generations)
        rospy.set_param(node + '/run/output', out_b)
        rospy.set_param(node + '/run/resume_from', checkpoint)
        rospy.set_param(node + '/run/checkpoint_every', 0)
        rospy.set_param(node + '/min_workers', 1)
        rospy.set_param(node + '/exit_when_done', True)
        rospy.set_param(node + '/exit_delay', 0.1)
        os.makedirs(out_b, exist_ok=True)
        optimizer = support.spawn_node('optimizer_node', '/run_b', 'optimizer', out_b)
        self.addCleanup(optimizer.stop)
        simulator = support.spawn_node('simulator_node', '/run_b', 'simulator_1', out_b)
        self.addCleanup(simulator.stop)

        code = optimizer.wait(20)
        self.assertEqual(code, 0, 'the resumed optimizer exited %s:\n%s' % (code, optimizer.log()))
        self.assertIn('resumed from %s at generation %d' % (checkpoint, half), optimizer.log())
        summary_b = support.read_summary(out_b)
        self.assertIsNotNone(summary_b, optimizer.log())
        self.assertEqual(summary_b['generations'], generations)
        simulator.stop()

        # The resumed run's history starts with A's, restored from the checkpoint.
        with open(os.path.join(out_a, 'metrics.csv')) as f:
            metrics_a = f.read().splitlines()
        with open(os.path.join(out_b, 'metrics.csv')) as f:
            metrics_b = f.read().splitlines()
        self.assertEqual(len(metrics_a), half + 1)
        self.assertEqual(len(metrics_b), generations + 1)
        self.assertEqual(metrics_b[:half + 1], metrics_a)

        reference = support.reference_run(os.path.join(out, 'eqd_run'), seed, generations)
        support.assert_same_file(self, os.path.join(reference, 'archive.csv'), os.path.join(out_b, 'archive.csv'))
        support.assert_same_file(self, os.path.join(reference, 'corrected_archive.csv'),
                                 os.path.join(out_b, 'corrected_archive.csv'))
        reference_half = support.reference_run(os.path.join(out, 'eqd_run_half'), seed, half)
        support.assert_same_file(self, os.path.join(reference_half, 'archive.csv'), os.path.join(out_a, 'archive.csv'))
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('checkpoint_resume_test')
    rostest.rosrun('extract_qd', 'checkpoint_resume', CheckpointResume, sys.argv)
