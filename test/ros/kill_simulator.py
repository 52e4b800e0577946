#!/usr/bin/env python3
"""Killing one of three simulators mid-run: the optimizer notices (worker_timeout 1 s), sends its
unanswered jobs to the others; a simulator started again under the dead one's name gets work on the
same request topic; the run completes, and its archive equals eqd_run's."""
import os
import sys
import unittest

import rosnode
import rospy
import rostest

from extract_qd.msg import GenerationStats, WorkerStatus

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
        beats = support.TopicLog('worker_status', WorkerStatus)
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
        support.wait_for(lambda: stats.last().live_workers == 2, 30, 'the optimizer to take %s for dead' % victim)
        # Restarted under the same name: the optimizer's publisher on its topic is the old one, and
        # must serve the new process once its subscription connects.
        seen = len(beats.messages())
        restarted = support.spawn_node('simulator_node', ns, 'simulator_1', out)
        self.addCleanup(restarted.stop)
        restart_generation = stats.last().generation

        def restarted_worked():
            return any(b.worker_id == victim and b.jobs_done > 0 for b in beats.messages()[seen:])
        support.wait_for(restarted_worked, 30, 'the restarted %s to evaluate jobs' % victim)
        rospy.loginfo('restarted %s after generation %d; it works from generation %d', victim, restart_generation,
                      stats.last().generation)

        summary = support.wait_for_summary(out, 45)
        self.assertEqual(summary['generations'], generations)
        support.wait_for(lambda: stats.last().generation == generations - 1, 10, 'the last generation_stats')
        history = stats.messages()
        self.assertEqual([s.generation for s in history], list(range(generations)),
                         'generation_stats lost or reordered messages')
        final = history[-1]
        self.assertLess(kill_generation, generations - 100, 'the kill did not land mid-run')
        self.assertLess(restart_generation, generations - 100, 'the restart did not land mid-run')
        self.assertEqual(final.live_workers, 3, 'the restarted worker is not in service at the end')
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
        restarted.stop()
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('kill_simulator_test')
    rostest.rosrun('extract_qd', 'kill_simulator', KillSimulator, sys.argv)
