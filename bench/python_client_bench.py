#!/usr/bin/env python3
"""Evaluations per second through the Python client (scripts/examples/numpy_arm_evaluator.py on
the external task numpy_arm) beside the C++ simulator node on the same arm (arm_fitness_noise,
the same shapes), with 1 and 2 evaluators, in one run; then both again when every evaluation (job)
takes 10 ms more (the numpy arm's task.evaluator.delay, the C++ task's debug_delay_per_job).

    source .workspace/devel/setup.bash
    /usr/bin/python3 bench/python_client_bench.py [--generations 60] [--slow-generations 3] [--port 11411]

Each configuration is one roslaunch of an EME run (S = 1024) on its own master; the figure is
summary.json's evaluations / optimisation_s (the corrected archive is not counted). Prints one
line per run and the Python / C++ ratio per evaluator count and delay.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile


def run(port, out, launch, args, overlay):
    env = dict(os.environ, ROS_MASTER_URI='http://localhost:%d' % port)
    cmd = ['roslaunch', '-p', str(port), 'extract_qd', launch, 'output_dir:=' + out, 'exit_when_done:=true',
           'seed:=1'] + args
    if launch == 'experiment.launch':
        cmd.append('image_every:=0')
    if overlay:
        cmd.append('config:=' + overlay)
    with open(out + '.log', 'w') as log:
        subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, timeout=1800)
    with open(os.path.join(out, 'summary.json')) as f:
        s = json.load(f)
    return s['evaluations'], s['optimisation_s']


def main():
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--generations', type=int, default=60, help='generations of the runs without delay')
    p.add_argument('--slow-generations', type=int, default=3, help='generations of the 10 ms runs')
    p.add_argument('--port', type=int, default=11411, help='ROS master port of the runs')
    a = p.parse_args()
    tmp = tempfile.mkdtemp(prefix='eqd_python_bench_')
    overlays = {}
    for name, text in (('cpp_slow', 'task: {debug_delay_per_job: 0.01}\n'),
                       ('python_slow', 'task: {evaluator: {delay: 0.01}}\n')):
        overlays[name] = os.path.join(tmp, name + '.yaml')
        with open(overlays[name], 'w') as f:
            f.write(text)
    rates = {}
    for delay in (0.0, 0.01):
        generations = a.generations if delay == 0 else a.slow_generations
        for workers in (1, 2):
            for path in ('cpp', 'python'):
                out = os.path.join(tmp, '%s_%d_%g' % (path, workers, delay))
                overlay = overlays['%s_slow' % path] if delay else ''
                if path == 'cpp':
                    launch, args = 'experiment.launch', ['task:=arm_fitness_noise', 'workers:=%d' % workers]
                else:
                    launch, args = 'numpy_arm_example.launch', ['evaluators:=%d' % workers]
                evaluations, seconds = run(a.port, out, launch, args + ['generations:=%d' % generations], overlay)
                rates[(path, workers, delay)] = evaluations / seconds
                print('python_client_bench: %-6s evaluators %d  delay %4.0f ms  %d generations  %8d evaluations  '
                      '%7.2f s  %9.0f evaluations/s' % (path, workers, delay * 1000, generations, evaluations, seconds,
                                                         rates[(path, workers, delay)]), flush=True)
    for delay in (0.0, 0.01):
        for workers in (1, 2):
            ratio = rates[('python', workers, delay)] / rates[('cpp', workers, delay)]
            print('python_client_bench: delay %2.0f ms, %d evaluators: Python / C++ = %.1f %%' %
                  (delay * 1000, workers, 100 * ratio))
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
