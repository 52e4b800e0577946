"""extract_qd's Python client: write `evaluate(genotype, samples, rng)`, the class does the rest.

    from extract_qd import Evaluator

See docs/protocol.md for the protocol it speaks and README "Evaluate on your own robot".
"""
from extract_qd.protocol import PROTOCOL_VERSION  # noqa: F401
from extract_qd.evaluator import Evaluator, EvaluationError  # noqa: F401
