"""campaign.py --run-one INDEX --spec SPEC: one Slurm array task."""
import argparse
import os
import signal
import socket
import sys
import time

from .plan import Run
from .progress import raise_interrupt
from .runners import finish, start, stop_run, wait_run
from .slurm import task_files
from .state import finished_state, read_json, write_json


def execute_spec_entry(run, spec, entry):
    """Runs one spec.json entry the way the local backend runs it (unless it is finished already);
    the run's status and message say how it ended. Returns the runner's exit code or None."""
    if finished_state(run):
        run.status, run.message = finished_state(run), 'finished before'
        return None
    eqd_run = spec['eqd_run']
    if not (os.path.isfile(eqd_run) and os.access(eqd_run, os.X_OK)):
        run.status = 'FAILED'
        run.message = 'eqd_run %s is not on node %s (build on a filesystem every node shares)' % (
            eqd_run, socket.gethostname())
        return None
    old = signal.signal(signal.SIGTERM, raise_interrupt)
    try:
        start(run, 'eqd_run', eqd_run, spec['threads'], {}, 0, spec['output'], command=entry['command'])
        returncode = wait_run(run)
    except KeyboardInterrupt:
        stop_run(run)
        if run.log_file:
            run.log_file.close()
        run.status = 'FAILED'
        run.message = 'stopped by SIGTERM or SIGINT (Slurm time limit, memory limit, scancel or node shutdown); log %s' % run.log
        return None
    finally:
        signal.signal(signal.SIGTERM, old)
    finish(run, returncode)
    return returncode


def run_one_main(argv):
    """An array task: runs run INDEX of the submission's spec.json and writes its exit file.
    Exit 0 finished or undefined, 1 failed, 2 bad call."""
    parser = argparse.ArgumentParser(prog='campaign.py --run-one', description=run_one_main.__doc__)
    parser.add_argument('--run-one', dest='index', type=int, required=True, metavar='INDEX')
    parser.add_argument('--spec', required=True, help='spec.json of a submission (OUTPUT/slurm/<submitted>/)')
    args = parser.parse_args(argv)
    spec = read_json(args.spec)
    if not isinstance(spec, dict) or not 0 <= args.index < len(spec.get('runs') or []):
        print('campaign.py --run-one: %s is no submission spec with a run %d' % (args.spec, args.index), file=sys.stderr)
        return 2
    entry = spec['runs'][args.index]
    run = Run.from_spec(entry)
    exit_path = task_files(os.path.dirname(os.path.abspath(args.spec)), args.index)[1]
    if os.path.exists(exit_path):
        os.remove(exit_path)   # of an earlier attempt (a requeued task)
    os.environ['EXTRACT_QD_CONFIG_DIR'] = spec['config_dir']
    job = '%s_%s' % (os.environ.get('SLURM_ARRAY_JOB_ID', '?'), os.environ.get('SLURM_ARRAY_TASK_ID', args.index))
    print('campaign.py --run-one %d: %s on %s (job %s)' % (args.index, run.label, socket.gethostname(), job), flush=True)
    started = time.time()
    returncode = execute_spec_entry(run, spec, entry)
    write_json(exit_path, {'index': args.index, 'label': run.label, 'directory': run.directory,
                           'fingerprint': run.fingerprint, 'status': run.status, 'message': run.message,
                           'returncode': returncode, 'seconds': round(time.time() - started, 3),
                           'host': socket.gethostname(), 'job': job, 'ended': time.strftime('%Y-%m-%dT%H:%M:%S')})
    print('campaign.py --run-one %d: %s %s' % (args.index, run.status, run.message), flush=True)
    return 0 if run.status in ('ok', 'undefined') else 1
