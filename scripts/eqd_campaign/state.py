"""Run state on disk: finished runs (resume by fingerprint), clearing a partial folder, JSON and log files."""
import json
import os
import shutil


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def finished_state(run):
    """'ok' or 'undefined' when the folder holds a finished run of this configuration, else None."""
    meta = read_json(os.path.join(run.directory, 'run.json'))
    if not meta or meta.get('fingerprint') != run.fingerprint:
        return None
    undefined = read_json(os.path.join(run.directory, 'undefined.json'))
    if undefined and undefined.get('fingerprint') == run.fingerprint:
        return 'undefined'
    summary = read_json(os.path.join(run.directory, 'summary.json'))
    if not isinstance(summary, dict) or 'corrected_qd_score' not in summary:
        return None
    for key, value in run.expected().items():
        if value is not None and summary.get(key) != value:
            return None
    if not os.path.exists(os.path.join(run.directory, 'metrics.csv')):
        return None
    return 'ok'


def clear_folder(run, output):
    """Deletes a partial run folder (only ever below the campaign output)."""
    real = os.path.realpath(run.directory)
    if not real.startswith(os.path.realpath(output) + os.sep):
        raise RuntimeError('refusing to delete %s: outside %s' % (real, output))
    if os.path.isdir(real):
        shutil.rmtree(real)


def write_json(path, data):
    tmp = '%s.tmp%d' % (path, os.getpid())
    with open(tmp, 'w') as f:
        json.dump(data, f, indent=1)
    os.replace(tmp, path)


def tail(path, lines=6):
    try:
        with open(path, errors='replace') as f:
            return ''.join(f.readlines()[-lines:])
    except OSError:
        return ''


def unfinished_runs(runs):
    """Marks the runs whose folders hold a finished run as such ('finished before'); returns the others."""
    todo = []
    for r in runs:
        state = finished_state(r)
        if state:
            r.status, r.message = state, 'finished before'
        else:
            todo.append(r)
    return todo
