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
    """Noise-free fitness (n) and descriptors (n x 2) of an n x dofs array of genotypes."""
    angles = numpy.cumsum(2.0 * numpy.pi * genes - numpy.pi, axis=1)
    end = numpy.exp(1j * angles).mean(axis=1)  # end-effector position, links of length 1/dofs
    fitness = -genes.std(axis=1)
    return fitness, numpy.stack([0.5 * (end.real + 1.0), 0.5 * (end.imag + 1.0)], axis=1)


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
        answer = self.evaluate_batch(genotype[numpy.newaxis, :], [samples], [rng])[0]
        if isinstance(answer, Exception):
            raise answer
        return answer

    def evaluate_batch(self, genotypes, samples, rngs):
        # Every job of a batch in one numpy call: this evaluation is so cheap that Python's cost per
        # call would dominate. evaluate() goes through here too, so both give the same bits.
        fitness, descriptors = arm(genotypes)
        ends = numpy.cumsum(samples)
        noise = numpy.empty((int(ends[-1]), 3))  # row: one sample's fitness, x and y noise
        for k, (n, rng) in enumerate(zip(samples, rngs)):
            rng.standard_normal(out=noise[ends[k] - n:ends[k]])  # job k's rows, from its own generator
            if self.delay > 0:
                time.sleep(self.delay)
        noisy_fitness = numpy.repeat(fitness, samples) + self.fitness_noise * noise[:, 0]
        noisy_descriptors = numpy.repeat(descriptors, samples, axis=0) + self.descriptor_noise * noise[:, 1:]
        answers = []
        for k, n in enumerate(samples):
            if genotypes[k, 0] > self.fail_above:
                answers.append(EvaluationError('gene 0 = %.6f is above fail_above = %g' % (genotypes[k, 0],
                                                                                         self.fail_above)))
            else:
                answers.append((noisy_fitness[ends[k] - n:ends[k]], noisy_descriptors[ends[k] - n:ends[k]]))
        return answers

    def ground_truth(self, genotype):
        fitness, descriptors = arm(genotype[numpy.newaxis, :])
        return fitness[0], descriptors[0]


if __name__ == '__main__':
    NumpyArm().run()
