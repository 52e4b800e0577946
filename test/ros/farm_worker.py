#!/usr/bin/env python3
"""A misbehaving simulator worker for the farm rostests (a rospy node; it evaluates nothing).

~behaviour:
  silent      heartbeats, never answers (a hung simulator)
  liar        answers every batch sent to it with well-formed but false results: fitness 0.5 for
              every sample, descriptor (0.5, 0.5) (better than any arm fitness, so a lie that got
              in would show in the archive)
  bad_status  answers every batch with an unknown result status (7)
  forger      a node without the key: unsigned heartbeats under its own name, and forged results
              for the first batches of other workers (FORGED_BATCHES), under their names, unsigned
              and signed with a wrong key
~key_file: sign heartbeats and results with this key (the run's shared key, or any other).
~task: the task it claims to run (default arm_fitness_noise); ~descriptor_dimension (2).
"""
import struct
import threading

import rospy

from extract_qd.msg import EvaluationRequest, EvaluationResults, JobResult, WorkerStatus

import eqd_test_support as support

FORGED_BATCHES = 40  # the forger forges this many batches, then only heartbeats


class FarmWorker(object):

    def __init__(self):
        self.name = rospy.get_name()
        self.behaviour = rospy.get_param('~behaviour')
        self.task = rospy.get_param('~task', 'arm_fitness_noise')
        self.dim = int(rospy.get_param('~descriptor_dimension', 2))
        self.genes = int(rospy.get_param('~genotype_size', 8))
        key_file = rospy.get_param('~key_file', '')
        self.key = support.read_key(key_file) if key_file else b''
        self.wrong_key = b'not-the-key-of-this-run-0123456789'
        self.lock = threading.Lock()
        self.answered = 0
        self.forged = 0
        self.results_pub = rospy.Publisher('evaluation_results', EvaluationResults, queue_size=1000)
        self.status_pub = rospy.Publisher('worker_status', WorkerStatus, queue_size=10)
        if self.behaviour == 'forger':
            # A snooper: it reads other workers' batches from the optimiser's copy of all of them
            # (deserialising only those it forges: the addressee is the second field).
            self.requests_sub = rospy.Subscriber('evaluation_requests', rospy.AnyMsg, self.on_raw_request,
                                                 queue_size=10000, tcp_nodelay=True)
        else:
            # Its own topic, even when silent: the optimiser sends work only to a connected worker.
            self.requests_sub = rospy.Subscriber(support.request_topic(self.name), EvaluationRequest,
                                                 self.on_request, queue_size=10000, tcp_nodelay=True)
        self.timer = rospy.Timer(rospy.Duration(0.25), self.beat)
        rospy.loginfo('farm worker %s: %s%s', self.name, self.behaviour, ' (signing)' if self.key else '')

    def beat(self, _event):
        # As real workers do: announce ourselves once the optimiser hears our results; the forger
        # also once it hears the copy of every batch (the test waits for its refusal to start the run).
        if self.results_pub.get_num_connections() < 1:
            return
        if self.behaviour == 'forger' and self.requests_sub.get_num_connections() < 1:
            return
        status = WorkerStatus(stamp=rospy.Time.now(), worker_id=self.name, task=self.task, threads=1,
                              jobs_done=self.answered, batches_pending=0,
                              protocol_version=support.PROTOCOL_VERSION, genotype_size=self.genes,
                              descriptor_size=self.dim)
        if self.behaviour != 'forger':
            status.signature = list(support.sign(self.key, support.canonical_status(status)))
        self.status_pub.publish(status)

    def lie(self, req, worker, status=JobResult.STATUS_OK):
        results = [JobResult(job_id=j.id, status=status, error='', fitness=[0.5] * j.samples,
                             descriptors=[0.5] * (j.samples * self.dim)) for j in req.jobs]
        return EvaluationResults(run_id=req.run_id, worker_id=worker, batch_id=req.batch_id, compute_time=0.001,
                                 results=results)

    def on_raw_request(self, raw):
        buff = raw._buff
        (n,) = struct.unpack_from('<I', buff, 0)            # run_id
        (m,) = struct.unpack_from('<I', buff, 4 + n)        # worker_id
        addressee = buff[8 + n:8 + n + m].decode('utf-8', 'replace')
        if addressee == self.name or self.forged >= FORGED_BATCHES:
            return
        self.forged += 1
        req = EvaluationRequest()
        req.deserialize(buff)
        self.on_request(req)

    def on_request(self, req):
        if self.behaviour == 'forger':
            if req.worker_id == self.name:
                return
            forged = self.lie(req, req.worker_id)
            self.results_pub.publish(forged)  # unsigned
            forged.signature = list(support.sign(self.wrong_key, support.canonical_results(forged)))
            self.results_pub.publish(forged)
            return
        if req.worker_id != self.name or self.behaviour == 'silent':
            return
        reply = self.lie(req, self.name, 7 if self.behaviour == 'bad_status' else JobResult.STATUS_OK)
        reply.signature = list(support.sign(self.key, support.canonical_results(reply)))
        with self.lock:
            self.answered += len(req.jobs)
        self.results_pub.publish(reply)


if __name__ == '__main__':
    rospy.init_node('farm_worker')
    FarmWorker()
    rospy.spin()
