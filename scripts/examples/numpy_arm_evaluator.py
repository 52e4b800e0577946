#!/usr/bin/env python3
"""A complete external evaluator: the planar redundant arm of the QD literature in numpy, served
to the optimiser through the Python client (`from extract_qd import Evaluator`).

It serves the external task `numpy_arm` (config/tasks/numpy_arm.yaml): 8 genes in [0, 1], joint
angles 2 pi x_i - pi accumulated along the chain, links of length 1/8, descriptor = end-effector
position mapped from [-1, 1]^2 to [0, 1]^2, fitness = minus the standard deviation of the genes,
Gaussian noise of task.evaluator.fitness_noise on the fitness and descriptor_noise on each
descriptor coordinate, drawn from the job's numpy.random.Generator (three standard normals per
sample, so sample s depends only on the job's seed and s).

    rosrun extract_qd numpy_arm_evaluator.py            # beside an optimizer running numpy_arm
    roslaunch extract_qd numpy_arm_example.launch       # a whole experiment against it

Its settings come from task.evaluator in experiment_config: fitness_noise, descriptor_noise,
fail_above (genotypes whose gene 0 exceeds it raise: a failed evaluation, for tests) and delay
(seconds slept per evaluation, a slow evaluator for benchmarks).
"""
import time

import numpy

from extract_qd import EvaluationError, Evaluator


def arm(genes):
    """Noise-free (fitness, descriptor) of a genotype."""
    angles = numpy.cumsum(2.0 * numpy.pi * genes - numpy.pi)
    n = genes.size
    x = numpy.cos(angles).sum() / n
    y = numpy.sin(angles).sum() / n
    return -numpy.sqrt(numpy.mean((genes - genes.mean()) ** 2)), numpy.array([0.5 * (x + 1.0), 0.5 * (y + 1.0)])


class NumpyArm(Evaluator):
    task = 'numpy_arm'
    genotype_size = 8
    descriptor_size = 2

    def configure(self, task_config):
        settings = task_config.get('evaluator') or {}
        self.fitness_noise = float(settings.get('fitness_noise', 0.1))
        self.descriptor_noise = float(settings.get('descriptor_noise', 0.0))
        self.fail_above = float(settings.get('fail_above', 2.0))
        self.delay = float(settings.get('delay', 0.0))

    def evaluate(self, genotype, samples, rng):
        if genotype[0] > self.fail_above:
            raise EvaluationError('gene 0 = %.6f is above fail_above = %g' % (genotype[0], self.fail_above))
        if self.delay > 0:
            time.sleep(self.delay)
        fitness, descriptor = arm(genotype)
        noise = rng.standard_normal((samples, 3))  # row s: sample s's fitness, x and y noise
        return fitness + self.fitness_noise * noise[:, 0], descriptor + self.descriptor_noise * noise[:, 1:]

    def ground_truth(self, genotype):
        return arm(genotype)


if __name__ == '__main__':
    NumpyArm().run()
