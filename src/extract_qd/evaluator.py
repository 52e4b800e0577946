"""The Python client of the evaluation protocol (docs/protocol.md).

Subclass `Evaluator`, set `task`, `genotype_size` and `descriptor_size`, write
`evaluate(genotype, samples, rng)`, and call `run()`. The class joins the optimiser's run (its
configuration comes from the latched `experiment_config`), announces itself by heartbeats, hears
its batches on its own topic (`<node name>/evaluation_requests`), evaluates their jobs on threads
or processes, answers each batch once, turns an exception into a failed job (STATUS_FAILED with
the error text), reports progress so slow batches are not sent elsewhere, and stops cleanly on
shutdown.

Private parameters (all optional; constructor arguments win over class attributes, parameters
over both): ~task, ~genotype_size, ~descriptor_size, ~workers (parallel evaluations, default 1),
~processes (true: a process pool, forked once configure() has run, instead of threads),
~heartbeat_rate (Hz, default 2),
~key_file (the run's shared key, for a signed run), ~min_result_subscribers (default 1).
"""
import concurrent.futures
import math
import multiprocessing
import struct
import threading
import time
import traceback

import numpy
import rospy
import yaml
from std_msgs.msg import String

from extract_qd import protocol
from extract_qd.msg import EvaluationRequest, EvaluationResults, JobResult, WorkerRefusal, WorkerStatus


class EvaluationError(Exception):
    """Raise it (or anything else) from evaluate() for a failed evaluation; its text is the job's error."""


_MASK64 = (1 << 64) - 1
_local = threading.local()  # one generator per evaluation thread (and per pool process)


def _splitmix64(x):
    """Next state and output of splitmix64 (Steele et al.): well-mixed 64-bit words from a seed."""
    x = (x + 0x9E3779B97F4A7C15) & _MASK64
    z = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return x, z ^ (z >> 31)


def pcg64_state(noise_seed):
    """The PCG64 state of a job: its 128-bit state and odd increment from four splitmix64 words of the
    seed. Setting it costs a few microseconds, where PCG64(seed)'s SeedSequence costs about 30."""
    x, a = _splitmix64(noise_seed & _MASK64)
    x, b = _splitmix64(x)
    x, c = _splitmix64(x)
    _, d = _splitmix64(x)
    return {'bit_generator': 'PCG64', 'state': {'state': (a << 64) | b, 'inc': ((c << 64) | d) | 1},
            'has_uint32': 0, 'uinteger': 0}


def job_rng(noise_seed):
    """The job's numpy.random.Generator: its draws depend on the job's noise seed alone (valid until the
    thread's next job: keep the numbers, not the generator)."""
    generator = getattr(_local, 'generator', None)
    if generator is None:
        generator = _local.generator = numpy.random.Generator(numpy.random.PCG64(0))
    generator.bit_generator.state = pcg64_state(noise_seed)
    return generator


def _flat_list(values):
    """Any array-like of numbers as a flat list of floats (a float64 ndarray without a copy)."""
    if type(values) is numpy.ndarray and values.dtype == numpy.float64:
        return values.ravel().tolist()
    return numpy.asarray(values, dtype=float).reshape(-1).tolist()


def _check_samples(fitness, descriptors, samples, descriptor_size):
    """evaluate()'s return value as flat lists, or EvaluationError saying what is wrong with it."""
    f = _flat_list(fitness)
    d = _flat_list(descriptors)
    if len(f) != samples:
        raise EvaluationError('evaluate() returned %d fitness values for %d samples' % (len(f), samples))
    if len(d) != samples * descriptor_size:
        raise EvaluationError('evaluate() returned %d descriptor values for %d samples of %d dimensions' %
                              (len(d), samples, descriptor_size))
    if not all(map(math.isfinite, f)) or not all(map(math.isfinite, d)):
        raise EvaluationError('evaluate() returned non-finite values')
    return f, d


def run_job(evaluator, genotype, samples, noise_seed, noise_free, perturbation_sigma, record_transitions):
    """One job: (status, error, fitness, descriptors). Never raises: failures become STATUS_FAILED."""
    try:
        if record_transitions:
            raise EvaluationError('this evaluator records no transitions (policy-gradient variations need a '
                                  'C++ task)')
        if perturbation_sigma > 0.0:
            raise EvaluationError('perturbation sampling (ARIA) is not supported by the Python client')
        genotype = numpy.asarray(genotype, dtype=float)
        if noise_free:
            fitness, descriptor = evaluator.ground_truth(genotype)
            f, d = _check_samples([fitness], [descriptor], 1, evaluator.descriptor_size)
        else:
            fitness, descriptors = evaluator.evaluate(genotype, samples, job_rng(noise_seed))
            f, d = _check_samples(fitness, descriptors, samples, evaluator.descriptor_size)
        return protocol.STATUS_OK, '', f, d
    except Exception as e:  # any failure of the user's code is a failed evaluation, never a dead node
        return protocol.STATUS_FAILED, _failure_text(e), [], []


def _failure_text(e):
    text = '%s: %s' % (type(e).__name__, e) if str(e) else type(e).__name__
    if not isinstance(e, EvaluationError) and e.__traceback__ is not None:
        where = traceback.extract_tb(e.__traceback__)[-1]
        text += ' (at %s:%d, in %s)' % (where.filename, where.lineno, where.name)
    return text


def _splitmix64_words(seeds, count):
    """pcg64_state's splitmix64 words for many seeds at once (numpy's uint64 arithmetic wraps as the
    masks above do): `count` arrays of words."""
    x = numpy.array(seeds, dtype=numpy.uint64)
    words = []
    for _ in range(count):
        x = x + numpy.uint64(0x9E3779B97F4A7C15)
        z = (x ^ (x >> numpy.uint64(30))) * numpy.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> numpy.uint64(27))) * numpy.uint64(0x94D049BB133111EB)
        words.append((z ^ (z >> numpy.uint64(31))).tolist())
    return words


def batch_rngs(noise_seeds):
    """One generator per job of a batch, each in its job's state (pcg64_state, computed for the
    whole batch at once)."""
    generators = getattr(_local, 'batch', None)
    if generators is None:
        generators = _local.batch = []
    while len(generators) < len(noise_seeds):
        generators.append(numpy.random.Generator(numpy.random.PCG64(0)))
    a, b, c, d = _splitmix64_words(noise_seeds, 4)
    for g, wa, wb, wc, wd in zip(generators, a, b, c, d):
        g.bit_generator.state = {'bit_generator': 'PCG64', 'state': {'state': (wa << 64) | wb,
                                                                      'inc': ((wc << 64) | wd) | 1},
                                 'has_uint32': 0, 'uinteger': 0}
    return generators[:len(noise_seeds)]


def run_batch(evaluator, jobs):
    """Every job of a batch, the plain ones (noisy samples of the genotype) through one call of
    evaluator.evaluate_batch(); same outcomes as run_job() for each."""
    outcomes = [None] * len(jobs)
    plain = []
    for i, j in enumerate(jobs):
        if j.noise_free or j.perturbation_sigma > 0.0 or j.record_transitions:
            outcomes[i] = run_job(evaluator, j.genotype, j.samples, j.noise_seed, j.noise_free,
                                  j.perturbation_sigma, j.record_transitions)
        else:
            plain.append(i)
    if not plain:
        return outcomes
    samples = [jobs[i].samples for i in plain]
    try:
        genotypes = numpy.array([jobs[i].genotype for i in plain], dtype=float)
        answers = evaluator.evaluate_batch(genotypes, samples, batch_rngs([jobs[i].noise_seed for i in plain]))
        if len(answers) != len(plain):
            raise EvaluationError('evaluate_batch() returned %d answers for %d jobs' % (len(answers), len(plain)))
    except Exception as e:  # the whole call failed: every job of it did
        answers = [e] * len(plain)
    for i, answer, n in zip(plain, answers, samples):
        if isinstance(answer, BaseException):
            outcomes[i] = (protocol.STATUS_FAILED, _failure_text(answer), [], [])
            continue
        try:
            f, d = _check_samples(answer[0], answer[1], n, evaluator.descriptor_size)
            outcomes[i] = (protocol.STATUS_OK, '', f, d)
        except Exception as e:
            outcomes[i] = (protocol.STATUS_FAILED, _failure_text(e), [], [])
    return outcomes


def job_result(job_id, status, error, fitness, descriptors):
    """A JobResult without genpy's generic constructor (a loop of setattr: 1.7 us of a job's 30 on
    the numpy arm); the same fields, no trajectories."""
    r = JobResult.__new__(JobResult)
    r.job_id, r.status, r.error, r.fitness, r.descriptors, r.trajectories = (job_id, status, error, fitness,
                                                                             descriptors, [])
    return r


_RESULT_STRUCTS = {}


def _result_struct(error_bytes, fitness_count, descriptor_count):
    """One JobResult without trajectories as genpy lays it out: job_id, status, error, fitness,
    descriptors, an empty trajectory array."""
    key = (error_bytes, fitness_count, descriptor_count)
    packer = _RESULT_STRUCTS.get(key)
    if packer is None:
        packer = _RESULT_STRUCTS[key] = struct.Struct('<QBI%dsI%ddI%ddI' % key)
    return packer


class FastEvaluationResults(EvaluationResults):
    """EvaluationResults whose serialize() writes genpy's bytes with one struct call per job (genpy's
    makes eight: 4 us of a numpy arm job's 30). Anything unusual (trajectories, a value genpy would
    reject) goes through genpy's own serialize(), so its bytes and its errors are genpy's. No
    __slots__ of its own: genpy's constructor reads the fields from the inherited ones."""

    def serialize(self, buff):
        try:
            if any(r.trajectories for r in self.results):
                raise TypeError('trajectories: genpy serialises them')
            run_id, worker_id = self.run_id.encode('utf-8'), self.worker_id.encode('utf-8')
            out = [struct.pack('<I%dsI%dsQdI' % (len(run_id), len(worker_id)), len(run_id), run_id, len(worker_id),
                               worker_id, self.batch_id, self.compute_time, len(self.results))]
            for r in self.results:
                error, f, d = r.error.encode('utf-8'), r.fitness, r.descriptors
                out.append(_result_struct(len(error), len(f), len(d)).pack(r.job_id, r.status, len(error), error,
                                                                           len(f), *f, len(d), *d, 0))
            signature = self.signature
            if isinstance(signature, (list, tuple)):
                signature = bytes(bytearray(signature))
            out.append(struct.pack('<I', len(signature)) + signature)
        except (TypeError, ValueError, AttributeError, struct.error, OverflowError):
            return super().serialize(buff)
        buff.write(b''.join(out))


_PROCESS_EVALUATOR = None  # the evaluator in each pool process


def _init_process(evaluator):
    global _PROCESS_EVALUATOR
    _PROCESS_EVALUATOR = evaluator


def _run_in_process(args):
    return run_job(_PROCESS_EVALUATOR, *args)


class Evaluator(object):
    """Base class of a Python evaluator. Override evaluate() (and optionally configure(), ground_truth())."""

    task = None             # the external task's task.name, announced in heartbeats
    genotype_size = None    # its task.genotype_size
    descriptor_size = None  # its task.descriptor_size

    def __init__(self, task=None, genotype_size=None, descriptor_size=None, workers=None, processes=None):
        if not rospy.core.is_initialized():
            rospy.init_node('evaluator', anonymous=True)
        self.task = str(rospy.get_param('~task', task or self.task or ''))
        self.genotype_size = int(rospy.get_param('~genotype_size', genotype_size or self.genotype_size or 0))
        self.descriptor_size = int(rospy.get_param('~descriptor_size', descriptor_size or self.descriptor_size or 0))
        for key, value in (('task', self.task), ('genotype_size', self.genotype_size),
                           ('descriptor_size', self.descriptor_size)):
            if not value:
                raise ValueError('parameter %s: set it (class attribute `%s`, constructor argument or private '
                                 'parameter) to the external task\'s task.%s' % (rospy.resolve_name('~' + key), key,
                                                                                key if key != 'task' else 'name'))
        self.workers = int(rospy.get_param('~workers', workers or 1))
        if self.workers < 1:
            raise ValueError('parameter %s must be >= 1' % rospy.resolve_name('~workers'))
        self.use_processes = bool(rospy.get_param('~processes', bool(processes)))
        rate = float(rospy.get_param('~heartbeat_rate', 2.0))
        if not rate > 0:
            raise ValueError('parameter %s must be > 0' % rospy.resolve_name('~heartbeat_rate'))
        self._min_subscribers = int(rospy.get_param('~min_result_subscribers', 1))
        key_file = rospy.get_param('~key_file', '')
        self._key = protocol.read_key(key_file) if key_file else b''
        self.name = rospy.get_name()
        self.config = None        # experiment_config as a dict, once received
        self.refusals = []        # reasons the optimiser gave for refusing this worker
        self.jobs_done = 0
        self.failed_jobs = 0
        self._deadline = 0.0      # task.evaluation_deadline: seconds one sample may take
        self._lock = threading.Condition()
        self._queue = []
        self._busy_batch = 0
        self._progress = 0
        self._stopping = False
        self._pool = None
        self._results_pub = rospy.Publisher('evaluation_results', EvaluationResults, queue_size=1000)
        self._status_pub = rospy.Publisher('worker_status', WorkerStatus, queue_size=10)
        self._subscribers = [
            rospy.Subscriber('experiment_config', String, self._on_config, queue_size=1),
            rospy.Subscriber('worker_refusals', WorkerRefusal, self._on_refusal, queue_size=10),
            # Our own topic: only our batches reach us (the optimiser sends nothing before it connects).
            rospy.Subscriber(protocol.request_topic(self.name), EvaluationRequest, self._on_request,
                             queue_size=1000, tcp_nodelay=True),
        ]
        self._heartbeat = rospy.Timer(rospy.Duration(1.0 / rate), self._beat)
        self._thread = threading.Thread(target=self._work, name='extract_qd-evaluator', daemon=True)
        self._thread.start()
        rospy.on_shutdown(self.stop)

    # --- what a user overrides -------------------------------------------------------------------

    def configure(self, task_config):
        """Called once with experiment_config's `task` section (a dict; its `evaluator` map is yours)."""

    def evaluate(self, genotype, samples, rng):
        """Returns (fitness, descriptors): `samples` fitness values and a samples x descriptor_size array.

        `genotype` is a numpy array; `rng` a numpy.random.Generator (PCG64) whose state derives from
        the job's noise seed alone (pcg64_state): draw every random number from it, in the same
        order for every sample, and the run is reproducible for any number of evaluators. Raise for
        a failed evaluation."""
        raise NotImplementedError('Evaluator.evaluate() must be overridden')

    def evaluate_batch(self, genotypes, samples, rngs):
        """Optional, for evaluations so cheap that Python's per-call cost matters: every plain job of a
        batch at once (threads: 1, no processes). `genotypes` is an n x genotype_size array,
        `samples` n counts, `rngs` n generators as evaluate() gets them. Returns n (fitness,
        descriptors) pairs, an exception in place of a failed job's. Not overridden: evaluate()."""
        raise NotImplementedError

    def ground_truth(self, genotype):
        """The noise-free (fitness, descriptor) of an external task with has_ground_truth: true."""
        raise EvaluationError('this evaluator has no ground truth (set has_ground_truth: false)')

    def report_progress(self):
        """Call it from a long evaluate() to say it is still working on the batch (threads only: in a
        pool process it does nothing, and the client reports progress after each job instead)."""
        if _PROCESS_EVALUATOR is not None:
            return  # in a pool process: the parent reports after each job
        with self._lock:
            self._progress += 1

    # --- running ---------------------------------------------------------------------------------

    def run(self):
        """Serves batches until ROS shuts down."""
        rospy.loginfo('%s: serving task %s (%d genes, %d descriptor dimensions), %d %s, protocol version %d',
                      self.name, self.task, self.genotype_size, self.descriptor_size, self.workers,
                      'processes' if self.use_processes else 'threads', protocol.PROTOCOL_VERSION)
        rospy.spin()
        self.stop()

    def stop(self):
        """Stops taking batches; the one being evaluated is abandoned (the optimiser sends it again)."""
        with self._lock:
            if self._stopping:
                return
            self._stopping = True
            self._lock.notify_all()
        self._heartbeat.shutdown()
        for s in self._subscribers:
            try:
                s.unregister()
            except Exception:  # rospy may be tearing the connection down already
                pass
        if self._pool is not None:
            if self.use_processes:
                self._pool.terminate()
            else:
                self._pool.shutdown(wait=False)

    # --- protocol --------------------------------------------------------------------------------

    def _on_config(self, msg):
        try:
            config = yaml.safe_load(msg.data)
            task = config['task']
        except Exception as e:
            rospy.logerr('%s: experiment_config is not a run configuration: %s', self.name, e)
            return
        if self.config == config:
            return  # the latched configuration again
        problems = []
        if task.get('name') != self.task:
            problems.append("the optimiser runs task '%s', this evaluator serves '%s'" % (task.get('name'), self.task))
        for key, mine in (('genotype_size', self.genotype_size), ('descriptor_size', self.descriptor_size)):
            if key in task and int(task[key]) != mine:
                problems.append('task.%s is %s, this evaluator has %d' % (key, task[key], mine))
        if problems:
            rospy.logerr('%s: not joining: %s', self.name, '; '.join(problems))
            return
        try:
            self.configure(task)
        except Exception as e:
            rospy.logerr('%s: configure() failed, not joining: %s: %s', self.name, type(e).__name__, e)
            return
        self._deadline = float(task.get('evaluation_deadline', 0.0) or 0.0)
        try:
            if self._pool is None:
                self._pool = self._make_pool()  # outside the lock: a forked child must not inherit it held
        except Exception as e:
            rospy.logerr('%s: cannot start %d evaluation %s, not joining: %s: %s', self.name, self.workers,
                         'processes' if self.use_processes else 'threads', type(e).__name__, e)
            return
        with self._lock:
            self.config = config
        rospy.loginfo('%s: joined the run of task %s', self.name, self.task)
        self._beat(None)

    def _make_pool(self):
        if self.workers == 1 and not self.use_processes:
            return None  # evaluated inline: no hand-over cost for cheap evaluations
        if self.use_processes:
            # Forked once configure() has run, so every process holds what it built; nothing is
            # pickled but the jobs' arguments and results (a script started through catkin's relay
            # defines its classes where pickle cannot find them, so spawn would fail). Evaluate in
            # them without ROS calls: only the forking thread lives on in a child.
            context = multiprocessing.get_context('fork')
            return context.Pool(self.workers, initializer=_init_process, initargs=(self,))
        return concurrent.futures.ThreadPoolExecutor(self.workers)

    def _on_refusal(self, msg):
        if msg.worker_id != self.name:
            return
        self.refusals.append(msg.reason)
        rospy.logerr('%s: the optimiser (protocol version %d) refuses this evaluator: %s', self.name,
                     msg.protocol_version, msg.reason)

    def _on_request(self, msg):
        if msg.worker_id != self.name:
            return
        if not protocol.verifies(self._key, protocol.canonical_request, msg):
            rospy.logwarn_throttle(10.0, '%s: ignoring batch %d: its tag does not verify with this evaluator\'s key',
                                   self.name, msg.batch_id)
            return
        with self._lock:
            self._queue.append(msg)
            self._lock.notify_all()

    def _beat(self, _event):
        if self.config is None or self._results_pub.get_num_connections() < self._min_subscribers:
            return  # join only once the optimiser (and a recorder) hears our results
        with self._lock:
            status = WorkerStatus(stamp=rospy.Time.now(), worker_id=self.name, task=self.task,
                                  threads=self.workers, jobs_done=self.jobs_done,
                                  batches_pending=len(self._queue) + (1 if self._busy_batch else 0),
                                  protocol_version=protocol.PROTOCOL_VERSION, genotype_size=self.genotype_size,
                                  descriptor_size=self.descriptor_size, progress_batch=self._busy_batch,
                                  progress=self._progress)
        status.signature = protocol.sign(self._key, protocol.canonical_status, status)
        try:
            self._status_pub.publish(status)
        except rospy.ROSException:
            pass  # shutting down

    def _work(self):
        while True:
            with self._lock:
                while not self._stopping and not self._queue:
                    self._lock.wait()
                if self._stopping:
                    return
                request = self._queue.pop(0)
                self._busy_batch = request.batch_id
                self._progress = 0
            try:
                reply = self._evaluate_batch(request)
            finally:
                with self._lock:
                    self._busy_batch = 0
            if reply is None:
                return
            reply.signature = protocol.sign(self._key, protocol.canonical_results, reply)
            try:
                self._results_pub.publish(reply)
            except rospy.ROSException:
                return

    def _evaluate_batch(self, request):
        start = time.time()
        if request.task != self.task:
            why = "the request is for task '%s', this evaluator serves '%s'" % (request.task, self.task)
            outcomes = [(protocol.STATUS_FAILED, why, [], []) for _ in request.jobs]
        else:
            batched = self._pool is None and type(self).evaluate_batch is not Evaluator.evaluate_batch
            args = [] if batched else [(j.genotype, j.samples, j.noise_seed, j.noise_free, j.perturbation_sigma,
                                        j.record_transitions) for j in request.jobs]
            outcomes = []
            if batched:
                outcomes = run_batch(self, request.jobs)
                with self._lock:
                    self._progress += len(request.jobs)
            elif self._pool is None:
                for a in args:
                    if self._stopping:
                        return None
                    outcomes.append(self._timed(run_job, self, *a))
            elif self.use_processes:
                for outcome in self._pool.imap(_run_in_process, args):
                    if self._stopping:
                        return None
                    outcomes.append(outcome)
                    self.report_progress()
            else:
                futures = [self._pool.submit(self._timed, run_job, self, *a) for a in args]
                for f in futures:
                    if self._stopping:
                        return None
                    outcomes.append(f.result())
        results = []
        for job, (status, error, fitness, descriptors) in zip(request.jobs, outcomes):
            # job_result: genpy's generic constructor costs more than the evaluation of an arm job.
            results.append(job_result(job.id, status, error, fitness, descriptors))
            if status != protocol.STATUS_OK:
                self.failed_jobs += 1
        with self._lock:
            self.jobs_done += len(request.jobs)
        return FastEvaluationResults(run_id=request.run_id, worker_id=self.name, batch_id=request.batch_id,
                                     compute_time=time.time() - start, results=results)

    def _timed(self, function, *args):
        begin = time.time()
        outcome = function(*args)
        self.report_progress()
        spent = time.time() - begin
        samples = args[2]
        if self._deadline > 0 and spent > self._deadline * max(1, samples):
            rospy.logwarn_throttle(30.0, '%s: one job took %.1f s, beyond the task\'s evaluation_deadline of %.1f s per '
                                   'sample: the optimiser may have sent it elsewhere meanwhile', self.name, spent,
                                   self._deadline)
        return outcome
