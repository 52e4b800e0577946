#!/usr/bin/env python3
"""The Python client's job handling without ROS running: reproducible generators, failures from
exceptions and from malformed returns, the batch path equal to the per-job path, and the message
tags of src/extract_qd/protocol.py (the C++ side checks them in the signed rostests)."""
import os
import sys
import unittest

import numpy

from extract_qd import Evaluator, protocol
import io

from extract_qd.evaluator import FastEvaluationResults, job_result, job_rng, pcg64_state, run_batch, run_job
from extract_qd.msg import EvaluationJob, JobResult, EvaluationResults, Trajectory

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts', 'examples'))
import numpy_arm_evaluator  # noqa: E402


def arm(fail_above=2.0, descriptor_noise=0.01):
    e = numpy_arm_evaluator.NumpyArm.__new__(numpy_arm_evaluator.NumpyArm)  # no ROS node
    e.descriptor_size = 2
    e.configure({'evaluator': {'fitness_noise': 0.1, 'descriptor_noise': descriptor_noise,
                               'fail_above': fail_above}})
    return e


class Broken(Evaluator):
    """An evaluator returning `answer` (or raising it); built without a ROS node."""
    descriptor_size = 2

    def __init__(self, answer):  # noqa: the base class's __init__ would start a ROS node
        self.answer = answer

    def evaluate(self, genotype, samples, rng):
        if isinstance(self.answer, Exception):
            raise self.answer
        return self.answer


class EvaluatorClient(unittest.TestCase):

    def test_a_jobs_samples_depend_only_on_its_seed(self):
        g = [0.1, 0.4, 0.2, 0.9, 0.5, 0.5, 0.3, 0.7]
        a = run_job(arm(), g, 3, 42, False, 0.0, False)
        job_rng(7).standard_normal(100)  # another job in between on this thread
        self.assertEqual(run_job(arm(), g, 3, 42, False, 0.0, False), a)
        self.assertNotEqual(run_job(arm(), g, 3, 43, False, 0.0, False), a)
        self.assertEqual(a[0], protocol.STATUS_OK)
        self.assertEqual((len(a[2]), len(a[3])), (3, 6))
        # Sample s is the same whatever the job's sample count (three draws per sample).
        self.assertEqual(run_job(arm(), g, 5, 42, False, 0.0, False)[2][:3], a[2])
        self.assertNotEqual(pcg64_state(1)['state'], pcg64_state(2)['state'])
        self.assertEqual(pcg64_state(1)['state']['inc'] % 2, 1)

    def test_failures_are_reported_never_raised(self):
        g = [0.95] + [0.5] * 7
        status, error, f, d = run_job(arm(fail_above=0.9), g, 2, 1, False, 0.0, False)
        self.assertEqual((status, f, d), (protocol.STATUS_FAILED, [], []))
        self.assertIn('EvaluationError: gene 0 = 0.950000 is above fail_above = 0.9', error)
        cases = [(ValueError('robot fell'), 'ValueError: robot fell (at '),
                 (([0.1], [[0.5, 0.5], [0.5, 0.5]]), 'returned 1 fitness values for 2 samples'),
                 (([0.1, 0.2], [0.5, 0.5, 0.5]), 'returned 3 descriptor values'),
                 (([0.1, float('nan')], [[0.5, 0.5], [0.5, 0.5]]), 'non-finite'),
                 ((None, None), 'returned')]
        for answer, expected in cases:
            status, error, _, _ = run_job(Broken(answer), g, 2, 1, False, 0.0, False)
            self.assertEqual(status, protocol.STATUS_FAILED, expected)
            self.assertIn(expected, error)
        for flags, expected in (((0.02, False), 'perturbation sampling'), ((0.0, True), 'records no transitions')):
            status, error, _, _ = run_job(arm(), g, 2, 1, False, flags[0], flags[1])
            self.assertEqual(status, protocol.STATUS_FAILED)
            self.assertIn(expected, error)
        status, error, _, _ = run_job(Broken(None), g, 1, 1, True, 0.0, False)  # no ground_truth()
        self.assertEqual(status, protocol.STATUS_FAILED)
        self.assertIn('no ground truth', error)

    def test_the_batch_path_gives_the_per_job_answers(self):
        rs = numpy.random.RandomState(0)
        jobs = [EvaluationJob(id=i, genotype=list(rs.rand(8)), samples=1 + i % 3, noise_seed=100 + i,
                              noise_free=i % 17 == 3) for i in range(120)]
        e = arm(fail_above=0.9)
        per_job = [run_job(e, j.genotype, j.samples, j.noise_seed, j.noise_free, 0.0, False) for j in jobs]
        self.assertEqual(run_batch(e, jobs), per_job)
        failed = [o for o in per_job if o[0] == protocol.STATUS_FAILED]
        self.assertGreater(len(failed), 3)
        truth = per_job[3]
        self.assertEqual((truth[0], len(truth[2]), len(truth[3])), (protocol.STATUS_OK, 1, 2))

    def test_result_tags_cover_every_sample(self):
        key = b'0123456789abcdef-key'
        msg = EvaluationResults(run_id='r', worker_id='/w', batch_id=3, compute_time=0.5,
                                results=[JobResult(job_id=1, status=0, fitness=[0.25], descriptors=[0.5, 0.5])])
        tag = protocol.tag(key, protocol.canonical_results(msg))
        self.assertEqual(len(tag), 32)
        self.assertTrue(protocol.verify(key, protocol.canonical_results(msg), tag))
        msg.results[0].fitness = [0.26]
        self.assertFalse(protocol.verify(key, protocol.canonical_results(msg), tag))
        self.assertEqual(protocol.tag(b'', b'x'), b'')
        self.assertEqual(protocol.sign(key, protocol.canonical_results, msg),
                         protocol.tag(key, protocol.canonical_results(msg)))
        self.assertEqual(protocol.sign(b'', protocol.canonical_results, msg), b'')
        msg.signature = tag
        self.assertFalse(protocol.verifies(key, protocol.canonical_results, msg))   # fitness changed above
        self.assertTrue(protocol.verifies(b'', protocol.canonical_results, msg))

    def test_fast_results_serialise_to_genpys_bytes(self):
        rng = numpy.random.default_rng(5)

        def both(**fields):
            results = fields.pop('results')
            plain = EvaluationResults(results=[JobResult(*r) for r in results], **fields)
            fast = FastEvaluationResults(results=[job_result(*r[:5]) if not r[5] else JobResult(*r)
                                                  for r in results], **fields)
            a, b = io.BytesIO(), io.BytesIO()
            plain.serialize(a)
            fast.serialize(b)
            return a.getvalue(), b.getvalue()

        jobs = [(i + 1, 0, '', rng.normal(size=2).tolist(), rng.uniform(size=4).tolist(), []) for i in range(50)]
        jobs += [(99, 1, 'EvaluationError: gène 0 = 2.5 > fail_above', [], [], []),   # non-ASCII error
                 (2 ** 64 - 1, 0, '', [float('1e308')], [0.0, -0.0], []),
                 (7, 0, '', [1, 2], [3, 4, 5, 6], [])]                                   # ints, as genpy takes them
        for signature in (b'', bytes(range(32)), list(range(32))):
            plain, fast = both(run_id='run-ü', worker_id='/w1', batch_id=12345678901, compute_time=0.25,
                               results=jobs, signature=signature)
            self.assertEqual(plain, fast)
            back = EvaluationResults()
            back.deserialize(fast)
            self.assertEqual(back.results[50].error, jobs[50][2])
            self.assertEqual(list(back.results[3].fitness), jobs[3][3])
        # Trajectories, and values genpy refuses, go through genpy itself: same bytes, same errors.
        steps = [(1, 0, '', [0.5], [0.5, 0.5], [Trajectory(1, [0.0, 1.0], [0.5], [1.0], True)])]
        plain, fast = both(run_id='r', worker_id='/w', batch_id=1, compute_time=0.0, results=steps, signature=b'')
        self.assertEqual(plain, fast)
        bad = FastEvaluationResults(run_id='r', worker_id='/w', batch_id=-1, compute_time=0.0, results=[],
                                    signature=b'')
        with self.assertRaises(Exception) as genpy_error:
            EvaluationResults(run_id='r', worker_id='/w', batch_id=-1, compute_time=0.0, results=[],
                              signature=b'').serialize(io.BytesIO())
        with self.assertRaises(type(genpy_error.exception)):
            bad.serialize(io.BytesIO())


if __name__ == '__main__':
    unittest.main()
