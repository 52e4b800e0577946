"""Slurm backend: one array job per submission, OUTPUT/slurm/<submitted>/, followed with squeue."""
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time

from .config import ACTIVE, CAMPAIGN_PY, CampaignError, config_dir
from .progress import closing, hms, Progress, raise_interrupt, report_run, write_manifest
from .runners import eqd_run_command, find_eqd_run, ok_message
from .state import finished_state, read_json, unfinished_runs, write_json


class SlurmError(Exception):
    """A Slurm command that is missing or failed."""


def require_tool(name):
    if not shutil.which(name):
        raise SlurmError('backend slurm: %s is not on PATH (install the Slurm client, e.g. Debian\'s slurm-client, '
                         'or load the cluster\'s Slurm module)' % name)


def slurm_call(cmd, timeout=60):
    require_tool(cmd[0])
    try:
        return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True,
                              timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise SlurmError('%s: %s' % (' '.join(cmd), e))


def array_indexes(text):
    """The indexes of an array range as squeue prints it: 3, 0-4, 0-9%2, [1,3,5-7] (N/A: none)."""
    out = []
    for part in text.split('%')[0].strip('[]').split(','):
        low, _, high = part.partition('-')
        if low.isdigit() and (not high or high.isdigit()):
            out += range(int(low), int(high or low) + 1)
    return out


def squeue_tasks(job_ids):
    """{(job id, array index): (state, reason)} of the array tasks squeue still lists (not ended)."""
    if not job_ids:
        return {}
    cmd = ['squeue', '--noheader', '--array', '--jobs=' + ','.join(sorted(job_ids)), '--format=%F|%K|%T|%r']
    proc = slurm_call(cmd)
    if proc.returncode != 0:
        if 'Invalid job id' in proc.stderr:   # every one of them ended long enough ago to be forgotten
            return {}
        raise SlurmError('%s failed (exit %d): %s' % (' '.join(cmd), proc.returncode, proc.stderr.strip()))
    tasks = {}
    for line in proc.stdout.splitlines():
        parts = line.strip().split('|')
        if len(parts) == 4:
            for index in array_indexes(parts[1]):
                tasks[(parts[0], index)] = (parts[2], parts[3])
    return tasks


def sacct_note(where):
    """'; Slurm state S, exit code C' of an ended array task from sacct, '' without accounting."""
    name = '%s_%d' % (where[0]['job_id'], where[1])
    try:
        proc = slurm_call(['sacct', '--noheader', '--parsable2', '--jobs=' + name, '--format=State,ExitCode'])
    except SlurmError:
        return ''
    lines = [l for l in proc.stdout.splitlines() if l.strip()]
    if proc.returncode != 0 or not lines or 'disabled' in proc.stdout + proc.stderr:
        return ''
    state, _, code = lines[0].partition('|')
    return '; Slurm state %s, exit code %s' % (state, code)


def task_files(submission_dir, index):
    """(Slurm output, exit file) of array task index."""
    return (os.path.join(submission_dir, 'task_%d.out' % index), os.path.join(submission_dir, 'task_%d.json' % index))


def load_submissions(output):
    """The earlier submissions into this campaign folder, oldest first: {'dir', 'job_id', 'submitted', 'runs'}."""
    root = os.path.join(output, 'slurm')
    found = []
    for name in sorted(os.listdir(root)) if os.path.isdir(root) else []:
        directory = os.path.join(root, name)
        job, spec = read_json(os.path.join(directory, 'job.json')), read_json(os.path.join(directory, 'spec.json'))
        if isinstance(job, dict) and isinstance(spec, dict) and job.get('job_id'):
            found.append({'dir': directory, 'job_id': str(job['job_id']), 'submitted': job.get('submitted', 0),
                          'runs': spec.get('runs', [])})
    return sorted(found, key=lambda s: s['submitted'])


def task_state(run, where, tasks):
    """(status, message, seconds) of a run submitted as array task where = (submission, index): from
    its run folder, else squeue's tasks, else the task's exit file; 'gone' when none of them says."""
    sub, index = where
    out, exit_path = task_files(sub['dir'], index)
    record = read_json(exit_path)
    record = record if isinstance(record, dict) else None
    seconds = record.get('seconds') if record else None
    state = finished_state(run)
    if state:
        return state, ok_message(run) if state == 'ok' else 'budget cannot be met', seconds
    name = '%s_%d' % (sub['job_id'], index)
    if (sub['job_id'], index) in tasks:
        state, reason = tasks[(sub['job_id'], index)]
        detail = ' (%s)' % reason if reason not in ('', 'None') else ''
        return 'queued' if state == 'PENDING' else 'running', 'job %s %s%s' % (name, state, detail), None
    if record and record.get('status') in ('ok', 'undefined'):
        return 'FAILED', ('array task %s ended %s, but its run folder no longer holds a finished run; log %s' %
                          (name, record['status'], run.log)), seconds
    if record:
        return 'FAILED', '%s; Slurm output %s' % (record.get('message') or 'exit %s' % record.get('returncode'), out), seconds
    return 'gone', ('array task %s ended without an exit file (stopped by Slurm: time limit, memory, node failure '
                    'or scancel?); log %s, Slurm output %s' % (name, run.log, out)), None


def classify(ctx, unfinished):
    """Each unfinished run's state from its newest submission. Returns (tracked {run: (submission,
    index)} of the runs queued or running, the others: failed before or never submitted)."""
    latest = {}
    for sub in load_submissions(ctx.output):
        for index, entry in enumerate(sub['runs']):
            latest[entry.get('directory')] = (sub, index)
    wheres = {r: latest.get(r.directory) for r in unfinished}
    tasks = squeue_tasks({w[0]['job_id'] for w in wheres.values() if w})
    tracked, rest = {}, []
    for r, where in wheres.items():
        if where is None:
            r.status, r.message = 'not submitted', ''
        elif where[0]['runs'][where[1]].get('fingerprint') != r.fingerprint:
            name = '%s_%d' % (where[0]['job_id'], where[1])
            if (where[0]['job_id'], where[1]) in tasks:
                raise CampaignError('run %s is queued or running as array task %s with another configuration; '
                                    'wait for it to end or scancel %s, then run again' % (r.label, name, name))
            r.status, r.message = 'not submitted', 'submitted before (%s) with another configuration' % name
        else:
            r.status, r.message, _ = task_state(r, where, tasks)
            if r.status == 'gone':
                r.status, r.message = 'FAILED', r.message + sacct_note(where)
        if r.status == 'running':
            r.started = time.time()
        if r.status in ACTIVE:
            tracked[r] = where
        else:
            rest.append(r)
    return tracked, rest


def new_submission_dir(output):
    stamp = time.strftime('%Y%m%d-%H%M%S')
    for n in range(1, 1000):
        path = os.path.join(output, 'slurm', stamp if n == 1 else '%s_%d' % (stamp, n))
        try:
            os.makedirs(path)
            return path
        except FileExistsError:
            continue
    raise CampaignError('cannot make a new submission folder in %s' % os.path.join(output, 'slurm'))


def sbatch_command(ctx, directory, count):
    """The sbatch command of an array job of count runs, its files in directory."""
    opts = ctx.slurm
    array = '0-%d' % (count - 1) + ('%%%d' % opts['max_running'] if opts.get('max_running') else '')
    cmd = ['sbatch', '--parsable', '--job-name=eqd_' + re.sub(r'[^A-Za-z0-9_.-]', '_', str(ctx.name)),
           '--array=' + array, '--output=' + os.path.join(directory, 'task_%a.out'), '--chdir=' + ctx.output,
           '--cpus-per-task=%d' % ctx.threads]
    for key in ('partition', 'time', 'mem'):
        if opts.get(key) is not None:
            cmd.append('--%s=%s' % (key, opts[key]))
    return cmd + opts['sbatch_args'] + [os.path.join(directory, 'job.sh')]


def job_script(ctx, spec_path):
    return '\n'.join([
        '#!/bin/bash',
        '# Array job of campaign %s, written by scripts/campaign.py on %s (sbatch command: job.json).' % (
            ctx.name, time.strftime('%Y-%m-%d %H:%M:%S')),
        '# Array task i runs run i of spec.json with the same eqd_run command, run folder, run.json and',
        '# run.log as the local backend, and writes task_<i>.json when it ends.',
        'exec %s %s --run-one "$SLURM_ARRAY_TASK_ID" --spec %s' % (
            shlex.quote(sys.executable), shlex.quote(CAMPAIGN_PY), shlex.quote(spec_path)), ''])


def submit(ctx, todo):
    """Writes a submission (spec.json, job.sh), submits todo as one array job with sbatch and writes
    job.json; returns the submission. sbatch refusing the job is a CampaignError (exit 2)."""
    directory = new_submission_dir(ctx.output)
    entries = [r.to_spec(eqd_run_command(r, ctx.eqd_run, ctx.threads)) for r in todo]
    spec_path = os.path.join(directory, 'spec.json')
    write_json(spec_path, {'campaign': ctx.name, 'campaign_file': os.path.abspath(ctx.args.campaign),
                           'output': ctx.output, 'config_dir': config_dir(None), 'eqd_run': ctx.eqd_run,
                           'threads': ctx.threads, 'runs': entries})
    with open(os.path.join(directory, 'job.sh'), 'w') as f:
        f.write(job_script(ctx, spec_path))
    os.chmod(os.path.join(directory, 'job.sh'), 0o755)
    cmd = sbatch_command(ctx, directory, len(todo))
    try:
        proc = slurm_call(cmd)
    except SlurmError:
        shutil.rmtree(directory, ignore_errors=True)
        raise
    job_id = proc.stdout.strip().split(';')[0]
    if proc.returncode != 0 or not job_id.isdigit():
        shutil.rmtree(directory, ignore_errors=True)
        raise CampaignError('sbatch refused the array job (exit %d): %s\n  command: %s' % (
            proc.returncode, (proc.stderr or proc.stdout).strip(), ' '.join(shlex.quote(c) for c in cmd)))
    write_json(os.path.join(directory, 'job.json'), {
        'job_id': job_id, 'submitted': time.time(), 'submitted_at': time.strftime('%Y-%m-%dT%H:%M:%S'),
        'command': cmd, 'runs': len(entries)})
    sub = {'dir': directory, 'job_id': job_id, 'runs': entries}
    for index, r in enumerate(todo):
        r.status, r.message = 'queued', 'job %s_%d submitted' % (job_id, index)
    return sub


def update_runs(ctx, tracked, progress, invocation, gone_since=None, grace=0.0):
    """Takes every queued or running run's new state and reports the ended ones. A task gone from
    squeue without an exit file is failed once that lasts grace seconds (the exit file may be late on
    a network filesystem). Returns True when a run ended."""
    active = [r for r in tracked if r.status in ACTIVE]
    tasks = squeue_tasks({tracked[r][0]['job_id'] for r in active})
    ended = changed = False
    for r in active:
        status, message, seconds = task_state(r, tracked[r], tasks)
        if status == 'gone':
            if gone_since is not None and time.time() - gone_since.setdefault(r, time.time()) < grace:
                continue
            status, message = 'FAILED', message + sacct_note(tracked[r])
        if status == 'running' and r.started is None:
            r.started = time.time()
        changed = changed or (status, message) != (r.status, r.message)
        r.status, r.message = status, message
        if status not in ACTIVE:
            r.duration = float(seconds if seconds is not None else time.time() - (r.started or time.time()))
            report_run(ctx, r, progress, [q for q in tracked if q.status == 'queued'],
                       [q for q in tracked if q.status == 'running'], invocation)
            ended = True
    if changed and not ended:
        write_manifest(ctx, invocation)
    return ended


def follow(ctx, tracked, progress, invocation):
    """Polls squeue every poll_s seconds until every tracked run's array task ended; a status line
    after a minute without news. SlurmError after 10 failed polls in a row."""
    poll = float(ctx.slurm['poll_s'])
    gone_since, errors, last_news = {}, 0, time.time()
    while any(r.status in ACTIVE for r in tracked):
        time.sleep(poll)
        try:
            news = update_runs(ctx, tracked, progress, invocation, gone_since, grace=max(3 * poll, 5.0))
            errors = 0
        except SlurmError as e:
            errors += 1
            print('campaign.py: %s (%d failed polls in a row)' % (e, errors), file=sys.stderr, flush=True)
            if errors >= 10:
                raise
            continue
        if news:
            last_news = time.time()
        elif time.time() - last_news > 60 and not ctx.args.quiet:
            last_news = time.time()
            queued = sum(r.status == 'queued' for r in tracked)
            running = [r.label for r in tracked if r.status == 'running']
            print('  ... %d queued, %d running%s; %d/%d done, elapsed %s' % (
                queued, len(running), (' (%s)' % ', '.join(running[:4]) + (', ...' if len(running) > 4 else ''))
                if running else '', progress.done, progress.total, hms(time.time() - progress.start)), flush=True)


def collect_hint(ctx):
    """The command that checks this campaign later: this one with --collect instead of --no-wait."""
    argv = [a for a in ctx.argv if a != '--no-wait']
    if '--collect' not in argv:
        argv.append('--collect')
    if '--backend' not in argv and not any(a.startswith('--backend=') for a in argv):
        argv += ['--backend', 'slurm']
    return ' '.join(shlex.quote(a) for a in [sys.executable, CAMPAIGN_PY] + argv)


def slurm_main(ctx):
    args = ctx.args
    unfinished = unfinished_runs(ctx.runs)
    tracked, rest = classify(ctx, unfinished)
    todo = [] if args.collect else rest
    if todo and not args.dry_run:
        require_tool('sbatch')
        ctx.eqd_run = find_eqd_run(args.eqd_run)
    print('campaign %s: %d runs (%d finished before, %d queued or running, %d to submit%s) -> %s; backend slurm, '
          '%d CPU(s) per run%s' % (ctx.name, len(ctx.runs), len(ctx.runs) - len(unfinished), len(tracked), len(rest),
                                   ', not with --collect' if args.collect and rest else '', ctx.output, ctx.threads,
                                   (', eqd_run ' + ctx.eqd_run) if ctx.eqd_run else ''), flush=True)
    if args.dry_run:
        if todo:
            print('  would submit %d runs as one array job: %s' % (len(todo), ' '.join(
                sbatch_command(ctx, os.path.join(ctx.output, 'slurm', '<submitted>'), len(todo)))))
        for r in todo:
            print('  would run %s' % r.label)
        return 0
    os.makedirs(ctx.output, exist_ok=True)
    invocation = {'started': time.strftime('%Y-%m-%dT%H:%M:%S'), 'backend': 'slurm', 'threads_per_run': ctx.threads,
                  'slurm_job': None, 'runs_submitted': len(todo), 'runs_done': 0, 'seconds': 0.0}
    if todo:
        sub = submit(ctx, todo)
        invocation['slurm_job'] = sub['job_id']
        tracked.update({r: (sub, index) for index, r in enumerate(todo)})
        print('submitted array job %s: %d runs (%s)' % (sub['job_id'], len(todo), sub['dir']), flush=True)
    write_manifest(ctx, invocation)
    progress = Progress(len(tracked), ctx.slurm.get('max_running') or max(1, len(tracked)), args.quiet)
    return slurm_follow(ctx, tracked, progress, invocation)


def slurm_follow(ctx, tracked, progress, invocation):
    """Waits for the tracked runs (unless --no-wait or --collect), then the closing summary."""
    args, interrupted = ctx.args, False
    old = signal.signal(signal.SIGTERM, raise_interrupt)
    try:
        if args.collect:
            update_runs(ctx, tracked, progress, invocation)
        elif not args.no_wait:
            follow(ctx, tracked, progress, invocation)
    except KeyboardInterrupt:
        interrupted = True
    except SlurmError as e:
        print('campaign.py: lost contact with Slurm: %s' % e, file=sys.stderr)
    finally:
        signal.signal(signal.SIGTERM, old)
    invocation['seconds'] = round(time.time() - progress.start, 1)
    write_manifest(ctx, invocation)
    code = closing(ctx, progress.start, interrupted)
    active = [r for r in tracked if r.status in ACTIVE]
    if active:
        jobs = sorted({tracked[r][0]['job_id'] for r in active})
        print('campaign.py: %s%d runs queued or running in job %s; they go on without this command. Check and '
              'record them with\n  %s\ncancel them with: scancel %s' % (
                  'stopped following; ' if interrupted else '', len(active), ', '.join(jobs), collect_hint(ctx),
                  ' '.join(jobs)), file=sys.stderr if interrupted else sys.stdout, flush=True)
    elif args.collect and any(r.status in ('FAILED', 'not submitted') for r in ctx.runs):
        print('campaign.py: run the command without --collect to submit the failed and missing runs', flush=True)
    return code
