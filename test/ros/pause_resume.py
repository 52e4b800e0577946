#!/usr/bin/env python3
"""pause (std_srvs/SetBool) stops dispatching: no request while paused, the generation count stands
still; after resume the run ends with the archive of an unpaused run (eqd_run, same seed)."""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from std_srvs.srv import SetBool

from extract_qd.msg import EvaluationRequest, GenerationStats

import eqd_test_support as support


class PauseResume(unittest.TestCase):

    def test_a_paused_run_sends_nothing_and_ends_with_the_unpaused_archive(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        generations = int(support.private_param('generations'))
        stats = support.TopicLog('generation_stats', GenerationStats)
        lock = threading.Lock()
        request_times = []

        def on_request(_msg):
            with lock:
                request_times.append(time.time())
        requests = rospy.Subscriber('evaluation_requests', EvaluationRequest, on_request, queue_size=100000)
        rospy.wait_for_service('pause', timeout=30)
        pause = rospy.ServiceProxy('pause', SetBool)
        support.wait_for(lambda: stats.last() is not None and stats.last().generation >= 60, 60,
                         'generation 60 of the run')
        answer = pause(True)
        self.assertTrue(answer.success)
        self.assertIn('paused at generation', answer.message)
        paused_at = time.time()
        time.sleep(0.5)  # the round out when the pause came may still close
        generation = stats.last().generation
        time.sleep(3.0)
        with lock:
            sent = [t for t in request_times if t > paused_at + 0.5]
        self.assertEqual(sent, [], '%d requests sent while paused' % len(sent))
        self.assertEqual(stats.last().generation, generation, 'generations closed while paused')
        self.assertLess(generation, generations - 10, 'the run was nearly over before the pause: nothing tested')
        self.assertIn('already paused', pause(True).message)
        answer = pause(False)
        self.assertTrue(answer.success)
        self.assertIn('resumed', answer.message)
        requests.unregister()

        summary = support.wait_for_summary(out, 60)
        self.assertEqual(summary['generations'], generations)
        self.assertEqual(summary['rejected_results'], 0)
        reference = support.reference_run(os.path.join(out, 'eqd_run'), seed, generations)
        for name in ('archive.csv', 'corrected_archive.csv'):
            support.assert_same_file(self, os.path.join(reference, name), os.path.join(out, name))
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('pause_resume_test')
    rostest.rosrun('extract_qd', 'pause_resume', PauseResume, sys.argv)
