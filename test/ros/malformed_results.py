#!/usr/bin/env python3
"""Invalid results published on evaluation_results are rejected and counted, the worker sending
them is quarantined, and the run's archive still equals eqd_run's.

The test joins the run as a fake worker, "saboteur": it sends heartbeats, so the optimizer hands it
batches, and it answers its first batches itself, before anyone else has those jobs, with one
invalid result per job, in turn: NaN fitness, an infinite descriptor, descriptors of the wrong
dimension, the wrong sample count, transitions the job did not ask for. Each answer also carries well-formed results (high fitness:
they would enter the archive if accepted) for ids that were never issued (0, 2^40 + k, a
re-evaluation id of a correction that does not exist) and for jobs of a generation that has
already closed: none of those was sent in that batch (not_in_batch). Each batch is answered a
second time, well-formed, under a foreign run_id. After three malformed batches (max_faults) the
optimizer quarantines the saboteur, which then goes silent; its jobs go to the two real
simulators, and the run completes.

Checks: rejected_results (last generation_stats and summary.json) counts at least every result
published (all are invalid; the real workers can only add late duplicates); the optimizer's
per-batch warnings on /rosout count the right reason for each malformed result (each job was
pending, so the rejection is not a duplicate's); it warned that it quarantined the saboteur; jobs
were resent; archive.csv equals eqd_run's."""
import os
import re
import sys
import threading
import unittest

import rospy
import rostest

from rosgraph_msgs.msg import Log
from extract_qd.msg import EvaluationRequest, EvaluationResults, GenerationStats, JobResult, Trajectory, WorkerStatus

import eqd_test_support as support

DIM = 2  # descriptor dimension of the arm
TASK = 'arm_fitness_noise'
KINDS = ('non_finite', 'non_finite', 'wrong_descriptor_dimension', 'wrong_sample_count',
         'malformed_transitions')  # by job index % len(KINDS)


def result(job_id, fitness, descriptors):
    return JobResult(job_id=job_id, status=JobResult.STATUS_OK, error='', fitness=list(fitness),
                     descriptors=list(descriptors))


def good(job_id, samples, fitness=0.5):
    """Well-formed and better than any arm fitness (at most 0): accepted, it would enter the archive."""
    return result(job_id, [fitness] * samples, [0.5] * (samples * DIM))


def malformed(index, job):
    s = job.samples
    kind = index % len(KINDS)
    if kind == 0:
        return result(job.id, [float('nan')] + [-0.1] * (s - 1), [0.5] * (s * DIM))
    if kind == 1:
        return result(job.id, [-0.1] * s, [0.5] * (s * DIM - 1) + [float('-inf')])
    if kind == 2:
        return result(job.id, [-0.1] * s, [0.5] * (s * (DIM + 1)))
    if kind == 3:
        return good(job.id, s + 1)
    # Well-formed samples, but transitions the job never asked for (the arm records none).
    r = good(job.id, s)
    r.trajectories = [Trajectory(steps=1, observations=[0.0, 0.0], actions=[0.0], rewards=[0.0], terminated=False)]
    return r


class Saboteur(object):

    def __init__(self, name, max_batches):
        self.name = name
        self.max_batches = max_batches
        self.lock = threading.Lock()
        self.silent = False
        self.batches = 0
        self.published = 0              # results published, under any run_id
        self.expected_warnings = {}     # reason -> results the optimizer must warn about
        self.stale = 0
        self.foreign = 0
        self.old_jobs = {}              # generation -> [(id, samples)] seen in requests of it
        self.pending_stale = []         # jobs of closed generations not yet used in a forged answer
        self.results_pub = rospy.Publisher('evaluation_results', EvaluationResults, queue_size=1000)
        self.status_pub = rospy.Publisher('worker_status', WorkerStatus, queue_size=10)
        # Its own batches on its own topic; every worker's from the optimiser's shared copy, to
        # forge answers for jobs of closed generations.
        self.requests_sub = rospy.Subscriber(support.request_topic(name), EvaluationRequest, self.on_request,
                                             queue_size=100000)
        self.copies_sub = rospy.Subscriber('evaluation_requests', EvaluationRequest, self.on_copy, queue_size=100000)
        self.timer = None

    def start_heartbeat(self):
        self.timer = rospy.Timer(rospy.Duration(0.25), self.beat)

    def beat(self, _event):
        with self.lock:
            if self.silent:
                return
        self.status_pub.publish(WorkerStatus(stamp=rospy.Time.now(), worker_id=self.name, task=TASK, threads=1,
                                             jobs_done=0, batches_pending=0,
                                             protocol_version=support.PROTOCOL_VERSION, genotype_size=8,
                                             descriptor_size=DIM))

    def warn(self, reason, n=1):
        self.expected_warnings[reason] = self.expected_warnings.get(reason, 0) + n

    def note_jobs(self, req):
        # Jobs of a closed generation: a request for generation g is only sent once every
        # generation before g has closed. Returns those seen so far, forgetting them.
        stale = [job for g, jobs in self.old_jobs.items() if g < req.generation for job in jobs]
        self.old_jobs = {g: jobs for g, jobs in self.old_jobs.items() if g >= req.generation}
        if req.generation not in self.old_jobs:
            self.old_jobs[req.generation] = [(j.id, j.samples) for j in req.jobs[:4]]
        return stale

    def on_copy(self, req):
        if req.worker_id == self.name:
            return  # ours arrive on our own topic
        with self.lock:
            self.pending_stale += self.note_jobs(req)

    def on_request(self, req):
        with self.lock:
            stale = self.pending_stale + self.note_jobs(req)
            self.pending_stale = []
            if req.worker_id != self.name or self.silent:
                return
            self.batches += 1
            bad = [malformed(i, job) for i, job in enumerate(req.jobs)]
            for i in range(len(req.jobs)):
                self.warn(KINDS[i % len(KINDS)])
            bad += [good(0, 2), good((1 << 40) + self.batches, 2), good((1 << 63) | (4000 << 40) | 1, 16)]
            bad += [good(job_id, samples) for job_id, samples in stale]
            self.warn('not_in_batch', 3 + len(stale))  # never issued, a correction's, a closed generation's
            self.stale += len(stale)
            self.results_pub.publish(EvaluationResults(run_id=req.run_id, worker_id=self.name, batch_id=req.batch_id,
                                                       compute_time=0.0, results=bad))
            foreign = [good(j.id, j.samples) for j in req.jobs]
            self.results_pub.publish(EvaluationResults(run_id='foreign-' + req.run_id, worker_id=self.name,
                                                       batch_id=req.batch_id, compute_time=0.0, results=foreign))
            self.foreign += len(foreign)
            self.published += len(bad) + len(foreign)
            if self.batches >= self.max_batches:
                self.silent = True  # from now on a dead worker: no heartbeat, no answer


class WarningLog(object):
    """Counts the reasons of the optimizer's per-batch 'rejected N results from saboteur in batch B:
    reason xK, ...' warnings on /rosout, and its quarantine warning."""
    PATTERN = re.compile(r'rejected (\d+) results from (\S+) in batch \d+: (.*)$')

    def __init__(self, node, worker):
        self.node, self.worker = node, worker
        self.lock = threading.Lock()
        self.counts = {}
        self.quarantined = False
        self.sub = rospy.Subscriber('/rosout', Log, self.on_log, queue_size=100000)

    def on_log(self, msg):
        if msg.name != self.node:
            return
        if 'quarantined worker %s ' % self.worker in msg.msg:
            self.quarantined = True
        m = self.PATTERN.search(msg.msg)
        if m and m.group(2) == self.worker:
            with self.lock:
                for part in m.group(3).split(', '):
                    reason, count = part.rsplit(' x', 1)
                    self.counts[reason] = self.counts.get(reason, 0) + int(count)

    def snapshot(self):
        with self.lock:
            return dict(self.counts)


class MalformedResults(unittest.TestCase):

    def test_malformed_results_are_rejected(self):
        out = support.private_param('output_dir')
        seed = int(support.private_param('seed'))
        generations = int(support.private_param('generations'))
        ns = rospy.get_namespace().rstrip('/')
        name = ns + '/saboteur'

        stats = support.TopicLog('generation_stats', GenerationStats)
        warnings = WarningLog(ns + '/optimizer', name)
        saboteur = Saboteur(name, int(support.private_param('sabotaged_batches')))
        support.wait_for_publisher(warnings.sub, ns + '/optimizer', 30)
        for endpoint, what in ((stats.subscriber, 'generation_stats'), (saboteur.copies_sub, 'evaluation_requests'),
                               (saboteur.results_pub, 'evaluation_results (the optimizer subscribing)'),
                               (saboteur.status_pub, 'worker_status (the optimizer subscribing)')):
            support.wait_for_connections(endpoint, 30, 'a connection on ' + what)
        # The optimizer waits for three live workers: the saboteur is the third.
        saboteur.start_heartbeat()

        summary = support.wait_for_summary(out, 45)
        self.assertEqual(summary['generations'], generations)
        support.wait_for(lambda: stats.last() is not None and stats.last().generation == generations - 1, 10,
                         'the last generation_stats')
        final = stats.last()
        with saboteur.lock:
            published, expected, batches = saboteur.published, dict(saboteur.expected_warnings), saboteur.batches
            stale, foreign = saboteur.stale, saboteur.foreign
        self.assertEqual(batches, saboteur.max_batches)
        self.assertGreater(stale, 0, 'no stale result was published')
        support.wait_for(lambda: all(warnings.snapshot().get(k, 0) >= n for k, n in expected.items()), 10,
                         'the optimizer warnings %s' % expected)
        rospy.loginfo('published %d invalid results (%d stale, %d foreign); warnings %s (expected %s); '
                      'rejected_results %d, resent_jobs %d', published, stale, foreign, warnings.snapshot(),
                      expected, final.rejected_results, final.resent_jobs)
        self.assertEqual(warnings.snapshot(), expected)
        self.assertTrue(warnings.quarantined, 'the optimizer did not warn that it quarantined the saboteur')
        # Every result published is invalid and was sent in the first generations (the run has
        # many more), so each was counted before the last generation closed.
        self.assertGreaterEqual(final.rejected_results, published)
        self.assertEqual(summary['rejected_results'], final.rejected_results)
        self.assertGreater(final.resent_jobs, 0)
        self.assertEqual(final.live_workers, 2)
        self.assertEqual([s.generation for s in stats.messages()], list(range(generations)))

        reference = support.reference_run(os.path.join(out, 'eqd_run'), seed, generations)
        support.assert_same_file(self, os.path.join(reference, 'archive.csv'), os.path.join(out, 'archive.csv'))
        support.assert_same_file(self, os.path.join(reference, 'corrected_archive.csv'),
                                 os.path.join(out, 'corrected_archive.csv'))
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('malformed_results_test')
    rostest.rosrun('extract_qd', 'malformed_results', MalformedResults, sys.argv)
