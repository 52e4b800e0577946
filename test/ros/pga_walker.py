#!/usr/bin/env python3
"""EPGA through ROS: transitions in the results, the same archive as eqd_run, a bag that replays."""
import os
import subprocess
import sys
import unittest

import rosbag
import yaml
import rospy
import rostest

import eqd_test_support as support

OVERLAY = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'pga_small.yaml')


class PgaWalker(unittest.TestCase):

    def test_epga_through_ros_matches_eqd_run_and_replays(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        generations = int(support.private_param('generations'))
        summary = support.wait_for_summary(out, 100)
        self.assertEqual(summary['generations'], generations)
        self.assertEqual(summary['corrected_with'], '3_reevaluations')
        self.assertIn('corrected_qd_score', summary)

        # Every result of an optimisation job carries one trajectory per sample, 4 bytes a value.
        bag_path = os.path.join(out, 'evaluations.bag')
        answered, trajectories, steps, config, records = set(), 0, 0, None, {}
        with rosbag.Bag(bag_path) as bag:
            for topic, msg, _ in bag.read_messages():
                if topic.endswith('experiment_config'):
                    config = yaml.safe_load(msg.data)
                if topic.endswith('evaluation_requests'):
                    for j in msg.jobs:
                        records[j.id] = j.record_transitions
                if not topic.endswith('evaluation_results'):
                    continue
                for r in msg.results:
                    if r.job_id >> 63:  # corrected-archive re-evaluations record nothing
                        self.assertEqual(len(r.trajectories), 0)
                        continue
                    answered.add(r.job_id)
                    # Offspring carry one trajectory per sample; re-evaluated elites none (the
                    # authors' emitter learns from its offspring only).
                    self.assertIn(r.job_id, records, 'job %d answered before it was requested' % r.job_id)
                    expected = len(r.fitness) if records[r.job_id] else 0
                    self.assertEqual(len(r.trajectories), expected, 'job %d' % r.job_id)
                    for t in r.trajectories:
                        trajectories += 1
                        steps += t.steps
                        self.assertEqual(len(t.observations), (t.steps + 1) * 17)
                        self.assertEqual(len(t.actions), t.steps * 6)
                        self.assertEqual(len(t.rewards), t.steps)
        # The overlay's for_variation section reached the optimizer node and was resolved away.
        self.assertIsNotNone(config)
        self.assertNotIn('for_variation', config)
        self.assertEqual(config['algorithm']['variation']['policy_gradient']['pg_training_steps'], 4)
        rospy.loginfo('bag: %d jobs, %d trajectories, %d transitions, %d bytes', len(answered), trajectories, steps,
                      os.path.getsize(bag_path))
        self.assertEqual(len(answered), summary['evaluations'])  # one sample a job; resends counted once
        self.assertGreater(steps, trajectories)

        reference = support.reference_run(os.path.join(out, 'eqd_run'), seed, generations, task='walker',
                                          algorithm='epga', extra=['--config', OVERLAY])
        support.assert_same_file(self, os.path.join(reference, 'archive.csv'), os.path.join(out, 'archive.csv'))
        support.assert_same_file(self, os.path.join(reference, 'corrected_archive.csv'),
                                 os.path.join(out, 'corrected_archive.csv'))

        proc = subprocess.run([support.find_executable('eqd_replay'), bag_path, '--output', os.path.join(out, 'replay')],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=60)
        self.assertEqual(proc.returncode, 0, proc.stdout)
        support.assert_same_file(self, os.path.join(out, 'archive.csv'), os.path.join(out, 'replay', 'archive.csv'))
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('pga_walker_test')
    rostest.rosrun('extract_qd', 'pga_walker', PgaWalker, sys.argv)
