#!/usr/bin/env python3
"""Killing one of three simulators mid-run: the optimizer notices (worker_timeout 1 s), sends its
unanswered jobs to the others, completes, and its archive equals eqd_run's."""
import os
import sys
import unittest

import rosnode
import rospy
import rostest

from extract_qd.msg import GenerationStats

import eqd_test_support as support


class KillSimulator(unittest.TestCase):

    def test_run_survives_a_dead_worker(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        generations = int(support.private_param('generations'))
        kill_after = int(support.private_param('kill_after'))
        ns = rospy.get_namespace().rstrip('/')
        victim = ns + '/simulator_1'
        os.makedirs(out, exist_ok=True)

        stats = support.TopicLog('generation_stats', GenerationStats)
        support.wait_for_connections(stats.subscriber, 30, 'a connection to generation_stats')
        # The optimizer waits for three live workers: the third one starts now that we listen.
        third = support.spawn_node('simulator_node', ns, 'simulator_3', out)
        self.addCleanup(third.stop)

        support.wait_for(lambda: stats.last() is not None and stats.last().generation >= kill_after, 30,
                         'generation %d to close' % kill_after)
        before = stats.messages()
        self.assertEqual(before[0].generation, 0, 'the test missed the first generations')
        self.assertTrue(all(s.live_workers == 3 for s in before), [s.live_workers for s in before])
        self.assertTrue(all(s.resent_jobs == 0 for s in before))
        killed, failed = rosnode.kill_nodes([victim])
        self.assertEqual((killed, failed), ([victim], []))
        kill_generation = stats.last().generation
        rospy.loginfo('killed %s after generation %d', victim, kill_generation)

        summary = support.wait_for_summary(out, 45)
        self.assertEqual(summary['generations'], generations)
        support.wait_for(lambda: stats.last().generation == generations - 1, 10, 'the last generation_stats')
        history = stats.messages()
        self.assertEqual([s.generation for s in history], list(range(generations)),
                         'generation_stats lost or reordered messages')
        final = history[-1]
        self.assertLess(kill_generation, generations - 100, 'the kill did not land mid-run')
        self.assertEqual(final.live_workers, 2)
        after = [s for s in history if s.generation > kill_generation]
        self.assertIn(2, [s.live_workers for s in after])
        rospy.loginfo('resent jobs %d; live workers after the kill %s', final.resent_jobs,
                      sorted(set(s.live_workers for s in after)))
        self.assertGreater(final.resent_jobs, 0, 'no job of the dead worker was sent again')
        self.assertEqual(summary['rejected_results'], final.rejected_results)

        reference = support.reference_run(os.path.join(out, 'eqd_run'), seed, generations)
        support.assert_same_file(self, os.path.join(reference, 'archive.csv'), os.path.join(out, 'archive.csv'))
        support.assert_same_file(self, os.path.join(reference, 'corrected_archive.csv'),
                                 os.path.join(out, 'corrected_archive.csv'))
        third.stop()
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('kill_simulator_test')
    rostest.rosrun('extract_qd', 'kill_simulator', KillSimulator, sys.argv)
