"""The evaluation protocol's constants and its optional message tags (docs/protocol.md).

The tag of a message is HMAC-SHA256, under the run's shared key, of a canonical encoding of every
field but the tag, in a fixed order: lengths and integers little-endian fixed width, doubles by
their IEEE-754 bits, strings as a u64 length then UTF-8 bytes. The C++ side is
include/extract_qd/runner/farm_messages.hpp; both must agree byte for byte.
"""
import hashlib
import hmac
import struct

# The version of docs/protocol.md this client speaks, announced in every heartbeat; the optimiser
# refuses other versions (C++: eqd::kProtocolVersion). Version 2: each worker hears its batches on
# its own topic (request_topic).
PROTOCOL_VERSION = 2

# The shared topic on which the optimiser publishes a copy of every batch, for monitors only.
REQUESTS_COPY_TOPIC = 'evaluation_requests'


def request_topic(worker_id):
    """The topic a worker hears its own batches on: `evaluation_requests` under its fully resolved
    node name (`rospy.get_name()`), i.e. its private `~evaluation_requests` (C++: eqd::request_topic)."""
    return worker_id + '/evaluation_requests'

STATUS_OK = 0
STATUS_FAILED = 1


def _u64(v):
    return struct.pack('<Q', v)


def _text(s):
    b = s.encode('utf-8') if isinstance(s, str) else bytes(s)
    return _u64(len(b)) + b


def _doubles(values):
    values = list(values)
    return _u64(len(values)) + struct.pack('<%dd' % len(values), *values)


def _floats(values):
    values = list(values)
    return _u64(len(values)) + struct.pack('<%df' % len(values), *values)


def canonical_request(msg):
    """The bytes an EvaluationRequest tag covers."""
    out = [_text('extract_qd/EvaluationRequest/2'), _text(msg.run_id), _text(msg.worker_id), _u64(msg.batch_id),
           _u64(msg.generation), _text(msg.task), struct.pack('<B', msg.purpose), _u64(len(msg.jobs))]
    for j in msg.jobs:
        out += [_u64(j.id), _u64(j.generation), _doubles(j.genotype), struct.pack('<I', j.samples),
                _u64(j.noise_seed), struct.pack('<d', j.perturbation_sigma),
                struct.pack('<BB', 1 if j.record_transitions else 0, 1 if j.noise_free else 0)]
    return b''.join(out)


def canonical_results(msg):
    """The bytes an EvaluationResults tag covers."""
    out = [_text('extract_qd/EvaluationResults/1'), _text(msg.run_id), _text(msg.worker_id), _u64(msg.batch_id),
           struct.pack('<d', msg.compute_time), _u64(len(msg.results))]
    for r in msg.results:
        out += [_u64(r.job_id), struct.pack('<B', r.status), _text(r.error), _doubles(r.fitness),
                _doubles(r.descriptors), _u64(len(r.trajectories))]
        for t in r.trajectories:
            out += [struct.pack('<I', t.steps), _floats(t.observations), _floats(t.actions), _floats(t.rewards),
                    struct.pack('<B', 1 if t.terminated else 0)]
    return b''.join(out)


def canonical_status(msg):
    """The bytes a WorkerStatus tag covers (the stamp as roscpp's toSec() computes it)."""
    stamp = float(msg.stamp.secs) + 1e-9 * float(msg.stamp.nsecs)
    return b''.join([_text('extract_qd/WorkerStatus/2'), _text(msg.worker_id), _text(msg.task),
                     struct.pack('<d', stamp), struct.pack('<I', msg.threads), _u64(msg.jobs_done),
                     _u64(msg.batches_pending),
                     struct.pack('<III', msg.protocol_version, msg.genotype_size, msg.descriptor_size),
                     _u64(msg.progress_batch), _u64(msg.progress)])


def read_key(path):
    """A key file's bytes without trailing whitespace; at least 16 bytes, as the C++ nodes require."""
    with open(path, 'rb') as f:
        key = f.read().rstrip(b' \t\r\n')
    if len(key) < 16:
        raise ValueError('the key in %s has %d bytes; use at least 16' % (path, len(key)))
    return key


def tag(key, data):
    """HMAC-SHA256 of `data` under `key` (bytes, for a uint8[] field); empty without a key."""
    if not key:
        return b''
    return hmac.new(key, data, hashlib.sha256).digest()


def sign(key, canonical, msg):
    """The tag of `msg` (canonical: canonical_request, canonical_results or canonical_status); empty
    without a key, and then the canonical bytes (about 2 us per job of a batch) are never built."""
    return tag(key, canonical(msg)) if key else b''


def verifies(key, canonical, msg):
    """True when `msg.signature` is the tag of `msg`; always True, building nothing, without a key."""
    return not key or verify(key, canonical(msg), msg.signature)


def verify(key, data, signature):
    """True when `signature` (uint8[] as bytes or list) is the tag of `data`; always True without a key."""
    if not key:
        return True
    return hmac.compare_digest(bytes(bytearray(signature)), hmac.new(key, data, hashlib.sha256).digest())
