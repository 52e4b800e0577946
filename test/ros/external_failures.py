#!/usr/bin/env python3
"""Failed evaluations from a Python evaluator are failed jobs and nothing else is lost; workers
announcing a wrong protocol version, task or genotype size are refused with the reason."""
import json
import os
import sys
import unittest

import rosbag
import rospy
import rostest

from extract_qd.msg import WorkerRefusal, WorkerStatus

import eqd_test_support as support

CORRECTION_BIT = 1 << 63  # correction jobs' ids (src/runner/distributed_run_internal.hpp)

IMPOSTORS = {  # name -> (protocol version, task, genotype size), expected reason
    'bad_version': ((99, 'numpy_arm', 8), 'it speaks protocol version 99, this optimiser speaks version %d' %
                    support.PROTOCOL_VERSION),
    'bad_task': ((support.PROTOCOL_VERSION, 'another_task', 8),
                 "it serves task 'another_task', this run needs 'numpy_arm'"),
    'bad_genes': ((support.PROTOCOL_VERSION, 'numpy_arm', 9), "it announces genotype_size 9, task 'numpy_arm' has 8 genes"),
}


class ExternalFailures(unittest.TestCase):

    def test_failures_stay_failures_and_impostors_are_refused(self):
        out = support.private_param('output_dir')
        generations = int(support.private_param('generations'))
        fail_above = float(support.private_param('fail_above'))
        ns = rospy.get_namespace().rstrip('/')
        refusals = support.TopicLog('worker_refusals', WorkerRefusal)
        support.wait_for_connections(refusals.subscriber, 30, 'the optimizer on worker_refusals')
        status_pub = rospy.Publisher('worker_status', WorkerStatus, queue_size=10)

        def impostors_beat(_event):
            for name, ((version, task, genes), _) in IMPOSTORS.items():
                status_pub.publish(WorkerStatus(stamp=rospy.Time.now(), worker_id='%s/%s' % (ns, name), task=task,
                                                threads=1, protocol_version=version, genotype_size=genes,
                                                descriptor_size=2))
        timer = rospy.Timer(rospy.Duration(0.25), impostors_beat)
        summary = support.wait_for_summary(out, 90)
        self.assertEqual(summary['generations'], generations)
        self.assertEqual(summary['corrected_with'], 'ground_truth')
        self.assertEqual(summary['rejected_results'], 0, 'the client\'s tags or answers were refused')

        def refused():
            got = {m.worker_id: m for m in refusals.messages()}
            return all('%s/%s' % (ns, n) in got for n in IMPOSTORS) and got
        got = support.wait_for(refused, 30, 'a refusal of every impostor')
        timer.shutdown()
        for name, (_, reason) in IMPOSTORS.items():
            msg = got['%s/%s' % (ns, name)]
            self.assertIn(reason, msg.reason)
            self.assertEqual(msg.protocol_version, support.PROTOCOL_VERSION)

        # The optimizer's own bag: every request and every result, valid or not.
        genes = {}
        impostor_requests = 0
        failed, ok = {}, set()
        with rosbag.Bag(os.path.join(out, 'evaluations.bag')) as bag:
            for topic, msg, _ in bag.read_messages():
                if topic.endswith('/evaluation_requests'):
                    impostor_requests += msg.worker_id.rsplit('/', 1)[-1] in IMPOSTORS
                    for j in msg.jobs:
                        genes[j.id] = (list(j.genotype), j.noise_free)
                elif topic.endswith('/evaluation_results'):
                    for r in msg.results:
                        if r.status == 0:
                            ok.add(r.job_id)
                        else:
                            failed.setdefault(r.job_id, []).append(r.error)
        self.assertEqual(impostor_requests, 0, 'a refused worker got work')
        should_fail = {i for i, (g, noise_free) in genes.items() if g[0] > fail_above and not noise_free}
        self.assertGreater(len(should_fail), 10, 'too few failing genotypes to test anything')
        self.assertEqual(set(failed), should_fail, 'jobs failed that should not have, or the reverse')
        for job_id, errors in failed.items():
            for e in errors:
                self.assertIn('EvaluationError: gene 0 = ', e)
                self.assertIn('above fail_above = 0.8', e)
        self.assertEqual(ok, set(genes) - should_fail, 'a job that should succeed has no successful answer')
        self.assertTrue(any(i & CORRECTION_BIT and genes[i][1] for i in genes),
                        'no noise-free correction job: where does the ground truth come from?')

        with open(os.path.join(out, 'workers.json')) as f:
            farm = json.load(f)
        self.assertEqual(farm['unsigned_rejected'], 0, 'a heartbeat or answer of the client did not verify')
        workers = {w['name']: w for w in farm['workers']}
        evaluators = {'%s/evaluator_%d' % (ns, i) for i in (1, 2)}
        self.assertEqual(set(workers), evaluators, 'workers.json: %s' % sorted(workers))
        for name in evaluators:
            w = workers[name]
            self.assertEqual(w['state'], 'active', name)
            self.assertEqual(w['rejected_batches'], 0, name)
            self.assertEqual(w['false_failures'], 0, name)
            self.assertGreater(w['results_accepted'], 0, name)
        self.assertGreaterEqual(sum(w['failures'] for w in workers.values()), len(should_fail))

        # Failed offspring never entered: no elite has a failing genotype; the archive is not empty.
        rows = support.csv_rows(os.path.join(out, 'archive.csv'))
        self.assertGreater(len(rows), 20)
        for row in rows:
            self.assertLessEqual(float(row['genotype'].split()[0]), fail_above)
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('external_failures_test')
    rostest.rosrun('extract_qd', 'external_failures', ExternalFailures, sys.argv)
