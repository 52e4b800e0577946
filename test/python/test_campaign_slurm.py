#!/usr/bin/env python3
"""scripts/campaign.py --backend slurm against a real single-node Slurm started by the test.

As root, the test starts munged (its own key and socket), slurmctld and slurmd with a generated
slurm.conf whose every path (state, spool, pid and log files, the munge socket) lies in a
temporary folder and whose ports are free ones, exports SLURM_CONF, and then:
  * runs a two-run campaign (two seeds of `me` on arm_fitness_noise, 5 generations) through the
    Slurm backend: one array job of two tasks; the run folders hold what the local backend writes
    (the same files, the same eqd_run command, the same archive byte for byte) and analyse.py reads
    them; the same command again submits nothing;
  * removes one run's summary.json, submits with --no-wait (exit 3) and --collects until done:
    only that run is submitted again;
  * a failing run is reported with its run.log and Slurm output paths (exit 1), and only it is
    submitted again; sbatch refusing the job and wrong options are errors naming them (exit 2).
The daemons are stopped by their pid files. Where Slurm cannot start (not root, slurm-wlm or munge
missing, a daemon that does not come up) the test FAILS with the reason and the daemons' logs.
About 30 s.

Runs under catkin_add_nosetests (catkin_make run_tests) or directly, as root:
    /usr/bin/python3 test/python/test_campaign_slurm.py
It needs a built eqd_run, found the way campaign.py finds it, and `scripts/install_deps.sh`'s
slurm-wlm and munge.
"""
import csv
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPTS = os.path.join(REPO, 'scripts')
PYTHON = '/usr/bin/python3' if os.path.exists('/usr/bin/python3') else sys.executable
DAEMONS = ('munged', 'slurmctld', 'slurmd')
TOOLS = ('munge', 'unmunge', 'sbatch', 'squeue', 'sinfo', 'scancel')
PARTITION = 'eqdtest'

sys.path.insert(0, SCRIPTS)
import campaign  # noqa: E402


def which(name):
    """name on PATH, or in the sbin folders a non-login root PATH may lack."""
    return shutil.which(name) or shutil.which(name, path='/usr/sbin:/sbin:/usr/local/sbin')


def free_ports(count):
    sockets = [socket.socket() for _ in range(count)]
    try:
        for s in sockets:
            s.bind(('127.0.0.1', 0))
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


def alive(pid):
    """True while pid runs (a zombie waiting for its parent counts as ended)."""
    try:
        with open('/proc/%d/stat' % pid) as f:
            return f.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except (OSError, IndexError):
        return False


class SingleNodeSlurm:
    """munged, slurmctld and slurmd as root with every file under root; stop() ends them by pid file."""

    def __init__(self, root):
        self.root = root
        self.conf = os.path.join(root, 'slurm.conf')
        self.munge_dir = os.path.join(root, 'munge')
        self.socket = os.path.join(self.munge_dir, 'munge.socket')
        self.pid_files = {'munged': os.path.join(self.munge_dir, 'munged.pid'),
                          'slurmctld': os.path.join(root, 'slurmctld.pid'),
                          'slurmd': os.path.join(root, 'slurmd.pid')}
        self.logs = {'munged': os.path.join(self.munge_dir, 'munged.log'),
                     'slurmctld': os.path.join(root, 'log', 'slurmctld.log'),
                     'slurmd': os.path.join(root, 'log', 'slurmd.log')}

    def fail(self, what):
        text = ['Slurm cannot start: %s' % what]
        for name, path in self.logs.items():
            text.append('--- %s (%s):\n%s' % (name, path, campaign.tail(path, 15) or '(no log)'))
        raise AssertionError('\n'.join(text))

    def call(self, cmd, what, timeout=30):
        try:
            proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True,
                                  timeout=timeout)
        except (OSError, subprocess.TimeoutExpired) as e:
            self.fail('%s: %s' % (what, e))
        if proc.returncode != 0:
            self.fail('%s exited %d: %s' % (what, proc.returncode, (proc.stderr + proc.stdout).strip()))
        return proc.stdout

    def start(self):
        if os.geteuid() != 0:
            self.fail('the test must run as root (munged, slurmd and SlurmUser=root); it runs as uid %d' % os.geteuid())
        missing = [n for n in DAEMONS + TOOLS if not which(n)]
        if missing:
            self.fail('%s not found; install slurm-wlm and munge (bash scripts/install_deps.sh)' % ', '.join(missing))
        self.start_munge()
        self.write_conf()
        os.environ['SLURM_CONF'] = self.conf
        self.call([which('slurmctld'), '-f', self.conf], 'slurmctld')
        self.call([which('slurmd'), '-f', self.conf], 'slurmd')
        self.wait_until_idle(30)

    def start_munge(self):
        os.makedirs(self.munge_dir, mode=0o711)
        os.chmod(self.munge_dir, 0o711)
        key = os.path.join(self.munge_dir, 'munge.key')
        with open(key, 'wb') as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o400)
        self.call([which('munged'), '--force', '--socket=' + self.socket, '--key-file=' + key,
                   '--log-file=' + self.logs['munged'], '--pid-file=' + self.pid_files['munged'],
                   '--seed-file=' + os.path.join(self.munge_dir, 'munged.seed')], 'munged')
        credential = self.call([which('munge'), '--socket=' + self.socket, '--no-input'], 'munge -n')
        proc = subprocess.run([which('unmunge'), '--socket=' + self.socket], input=credential,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=30)
        if proc.returncode != 0 or 'Success' not in proc.stdout:
            self.fail('munge -n | unmunge does not report Success: %s' % proc.stdout.strip())

    def node_size(self):
        """(CPUs, RealMemory in MB) as slurmd -C measures them (what slurmd checks the node against)."""
        found = dict(re.findall(r'(CPUs|RealMemory)=(\d+)', self.call([which('slurmd'), '-C'], 'slurmd -C')))
        if 'CPUs' not in found or 'RealMemory' not in found:
            self.fail('slurmd -C names no CPUs and RealMemory')
        return int(found['CPUs']), int(found['RealMemory'])

    def write_conf(self):
        host = socket.gethostname().split('.')[0]
        cpus, mem_mb = self.node_size()
        for sub in ('state', 'spool', 'log'):
            os.makedirs(os.path.join(self.root, sub))
        ctld_port, slurmd_port = free_ports(2)
        lines = ['ClusterName=eqdtest%d' % os.getpid(), 'SlurmctldHost=%s(127.0.0.1)' % host,
                 'SlurmctldPort=%d' % ctld_port, 'SlurmdPort=%d' % slurmd_port, 'SlurmUser=root',
                 'AuthType=auth/munge', 'CredType=cred/munge', 'AuthInfo=socket=' + self.socket,
                 'ProctrackType=proctrack/linuxproc', 'TaskPlugin=task/none', 'SelectType=select/cons_tres',
                 'SelectTypeParameters=CR_CPU', 'ReturnToService=2', 'MpiDefault=none',
                 'JobAcctGatherType=jobacct_gather/none', 'AccountingStorageType=accounting_storage/none',
                 'JobCompType=jobcomp/none', 'StateSaveLocation=' + os.path.join(self.root, 'state'),
                 'SlurmdSpoolDir=' + os.path.join(self.root, 'spool'),
                 'SlurmctldPidFile=' + self.pid_files['slurmctld'], 'SlurmdPidFile=' + self.pid_files['slurmd'],
                 'SlurmctldLogFile=' + self.logs['slurmctld'], 'SlurmdLogFile=' + self.logs['slurmd'],
                 'NodeName=%s NodeAddr=127.0.0.1 CPUs=%d RealMemory=%d State=UNKNOWN' % (
                     host, cpus, max(1, int(mem_mb * 0.9))),
                 'PartitionName=%s Nodes=%s Default=YES MaxTime=INFINITE State=UP' % (PARTITION, host)]
        with open(self.conf, 'w') as f:
            f.write('\n'.join(lines) + '\n')

    def wait_until_idle(self, seconds):
        deadline, state = time.time() + seconds, ''
        while time.time() < deadline:
            proc = subprocess.run([which('sinfo'), '--noheader', '--format=%T'], stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, universal_newlines=True, timeout=30)
            state = proc.stdout.strip()
            if proc.returncode == 0 and state == 'idle':
                return
            time.sleep(0.3)
        self.fail('the node is not idle after %d s (sinfo: %s)' % (seconds, state or 'nothing'))

    def drain(self, seconds=30):
        """Waits until squeue lists no job, scancelling what is left after seconds: a job step still
        ending when slurmd stops would outlive it. Only while slurmctld runs (its pid file)."""
        if not os.path.exists(self.pid_files['slurmctld']) or not which('squeue'):
            return
        env = dict(os.environ, SLURM_CONF=self.conf)
        deadline = time.time() + seconds
        while time.time() < deadline:
            proc = subprocess.run([which('squeue'), '--noheader', '--format=%i'], stdout=subprocess.PIPE,
                                  stderr=subprocess.DEVNULL, universal_newlines=True, env=env, timeout=30)
            if proc.returncode != 0 or not proc.stdout.strip():
                return
            time.sleep(0.2)
        subprocess.run([which('scancel'), '--user=root'], env=env, timeout=30)
        time.sleep(2)

    def own_steps(self):
        """slurmstepd processes of this cluster: their working folder (slurmd's log folder) is ours."""
        pids = []
        for name in os.listdir('/proc'):
            try:
                with open('/proc/%s/cmdline' % name, 'rb') as f:
                    if not f.read().startswith(b'slurmstepd'):
                        continue
                cwd = os.readlink('/proc/%s/cwd' % name)
            except OSError:
                continue
            if cwd.startswith(self.root + os.sep) and alive(int(name)):
                pids.append(int(name))
        return pids

    def stop(self):
        """Drains the queue, then SIGTERM to each daemon named by its pid file (SIGKILL after 10 s), and
        SIGKILL to a job step of ours left behind (slurmstepd ignores SIGTERM); returns what ran."""
        self.drain()
        stopped = []
        for name in ('slurmd', 'slurmctld', 'munged'):
            try:
                with open(self.pid_files[name]) as f:
                    pid = int(f.read().split()[0])
            except (OSError, ValueError, IndexError):
                continue
            if not alive(pid):
                continue
            os.kill(pid, signal.SIGTERM)
            deadline = time.time() + 10
            while alive(pid) and time.time() < deadline:
                time.sleep(0.1)
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
            stopped.append((name, pid))
        for pid in self.own_steps():
            os.kill(pid, signal.SIGKILL)
            stopped.append(('slurmstepd', pid))
        return stopped


def load(path):
    with open(path) as f:
        return json.load(f)


def text(path):
    with open(path) as f:
        return f.read()


def load_when_written(path, seconds=20):
    """A task's exit file: campaign.py may end on the finished run folder just before the task writes it."""
    deadline = time.time() + seconds
    while not os.path.exists(path) and time.time() < deadline:
        time.sleep(0.2)
    return load(path)


def run_script(name, *args):
    proc = subprocess.run([PYTHON, os.path.join(SCRIPTS, name)] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=120)
    return proc.returncode, proc.stdout, proc.stderr


class SlurmCampaignTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.eqd_run = campaign.find_eqd_run()
        cls.tmp = tempfile.mkdtemp(prefix='eqd_slurm_test_')
        os.chmod(cls.tmp, 0o711)  # munged wants its socket's folders searchable
        cls.old_conf = os.environ.get('SLURM_CONF')
        cls.slurm = SingleNodeSlurm(os.path.join(cls.tmp, 'slurm'))
        os.makedirs(cls.slurm.root)
        try:
            cls.slurm.start()
        except BaseException:
            cls.slurm.stop()
            shutil.rmtree(cls.tmp, ignore_errors=True)
            raise

    @classmethod
    def tearDownClass(cls):
        stopped = cls.slurm.stop()
        if cls.old_conf is None:
            os.environ.pop('SLURM_CONF', None)
        else:
            os.environ['SLURM_CONF'] = cls.old_conf
        left = [name for name, pid in stopped if alive(pid)]
        steps = [pid for name, pid in stopped if name == 'slurmstepd']
        if steps:
            print('test_campaign_slurm: killed job steps left behind: %s' % steps, file=sys.stderr)
        shutil.rmtree(cls.tmp, ignore_errors=True)
        assert not left, 'daemons still running after SIGKILL: %s' % left

    def write_campaign(self, name, tasks='tasks: [arm_fitness_noise]\n'):
        path = os.path.join(self.tmp, name + '.yaml')
        with open(path, 'w') as f:
            f.write('name: %s\npresets: [me]\nseeds: 2\nthreads: 1\nbackend: slurm\n'
                    'set: {run.generations: 5, algorithm.sampling_size: 256}\n'
                    'slurm: {poll_s: 0.5, time: "5", mem: 200}\n%s' % (name, tasks))
        return path

    def slurm_campaign(self, path, output, *extra):
        return run_script('campaign.py', path, '--output', output, '--eqd-run', self.eqd_run,
                          '--partition', PARTITION, *extra)

    def submissions(self, output):
        root = os.path.join(output, 'slurm')
        return sorted(os.listdir(root)) if os.path.isdir(root) else []

    def check_like_local(self, path, output):
        """The Slurm run folders hold what the local backend writes for the same campaign."""
        local = os.path.join(self.tmp, 'local_' + os.path.basename(output))
        rc, stdout, stderr = run_script('campaign.py', path, '--output', local, '--eqd-run', self.eqd_run,
                                        '--backend', 'local')
        self.assertEqual(rc, 0, stdout + stderr)
        for seed in (1, 2):
            ours = os.path.join(output, 'arm_fitness_noise', 'me', 'seed_%d' % seed)
            theirs = os.path.join(local, 'arm_fitness_noise', 'me', 'seed_%d' % seed)
            self.assertEqual(sorted(os.listdir(ours)), sorted(os.listdir(theirs)))
            meta = load(os.path.join(ours, 'run.json'))
            local_meta = load(os.path.join(theirs, 'run.json'))
            self.assertEqual(meta['command'][:-1], local_meta['command'][:-1])
            self.assertEqual((meta['command'][-1], local_meta['command'][-1]), (ours, theirs))
            self.assertEqual(meta['fingerprint'], local_meta['fingerprint'])
            with open(os.path.join(ours, 'corrected_archive.csv'), 'rb') as a, \
                    open(os.path.join(theirs, 'corrected_archive.csv'), 'rb') as b:
                self.assertEqual(a.read(), b.read(), 'seed %d: another archive than the local run' % seed)

    def test_two_runs_analysed_and_not_resubmitted(self):
        path = self.write_campaign('two')
        out = os.path.join(self.tmp, 'two')
        rc, stdout, stderr = self.slurm_campaign(path, out)
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('2 runs (0 finished before, 0 queued or running, 2 to submit)', stdout)
        self.assertIn('submitted array job', stdout)
        [sub] = self.submissions(out)
        sub = os.path.join(out, 'slurm', sub)
        job = load(os.path.join(sub, 'job.json'))
        for arg in ('--array=0-1', '--cpus-per-task=1', '--partition=' + PARTITION, '--time=5', '--mem=200'):
            self.assertIn(arg, job['command'])
        for index, seed in ((0, 1), (1, 2)):
            folder = os.path.join(out, 'arm_fitness_noise', 'me', 'seed_%d' % seed)
            summary = load(os.path.join(folder, 'summary.json'))
            self.assertEqual((summary['seed'], summary['generations'], summary['sampling_size']), (seed, 5, 256))
            self.assertTrue(text(os.path.join(folder, 'run.log')).startswith('$ ' + self.eqd_run))
            ended = load_when_written(os.path.join(sub, 'task_%d.json' % index))
            self.assertEqual((ended['status'], ended['returncode'], ended['job']), ('ok', 0, '%s_%d' % (job['job_id'], index)))
            self.assertIn('--run-one %d: arm_fitness_noise/me/seed_%d' % (index, seed),
                          text(os.path.join(sub, 'task_%d.out' % index)))
        manifest = load(os.path.join(out, 'campaign.json'))
        self.assertEqual([r['status'] for r in manifest['runs']], ['ok', 'ok'])
        self.assertEqual(manifest['backend'], 'slurm')
        self.check_like_local(path, out)

        rc, stdout, stderr = run_script('analyse.py', out)
        self.assertEqual(rc, 0, stdout + stderr)
        with open(os.path.join(out, 'report', 'results.csv')) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(sorted((r['method'], r['seed'], r['status']) for r in rows),
                         [('me', '1', 'ok'), ('me', '2', 'ok')])

        # The same command again: everything is finished, nothing is submitted.
        summary = os.path.join(out, 'arm_fitness_noise', 'me', 'seed_1', 'summary.json')
        stamp = os.stat(summary).st_mtime_ns
        rc, stdout, stderr = self.slurm_campaign(path, out)
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('2 runs (2 finished before, 0 queued or running, 0 to submit)', stdout)
        self.assertNotIn('submitted array job', stdout)
        self.assertEqual(len(self.submissions(out)), 1)
        self.assertEqual(os.stat(summary).st_mtime_ns, stamp)

        self.check_lost_run_resubmitted(path, out, summary, stamp)

    def check_lost_run_resubmitted(self, path, out, summary, stamp):
        """One run lost: --no-wait submits only it (exit 3: queued), --collect follows it to the end."""
        os.remove(os.path.join(out, 'arm_fitness_noise', 'me', 'seed_2', 'summary.json'))
        rc, stdout, stderr = self.slurm_campaign(path, out, '--no-wait')
        self.assertEqual(rc, 3, stdout + stderr)
        self.assertIn('2 runs (1 finished before, 0 queued or running, 1 to submit)', stdout)
        self.assertIn('--collect', stdout)
        self.assertEqual(len(self.submissions(out)), 2)
        spec = load(os.path.join(out, 'slurm', self.submissions(out)[-1], 'spec.json'))
        self.assertEqual([r['label'] for r in spec['runs']], ['arm_fitness_noise/me/seed_2'])
        deadline = time.time() + 60
        while rc == 3 and time.time() < deadline:
            time.sleep(0.5)
            rc, stdout, stderr = self.slurm_campaign(path, out, '--collect')
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('2 ok', stdout)
        self.assertEqual(len(self.submissions(out)), 2, '--collect submitted something')
        self.assertEqual(os.stat(summary).st_mtime_ns, stamp)
        self.assertTrue(os.path.exists(os.path.join(out, 'arm_fitness_noise', 'me', 'seed_2', 'summary.json')))

    def test_a_failing_run_is_reported_and_only_it_resubmitted(self):
        path = self.write_campaign('failing', 'tasks:\n  arm_fitness_noise: {seeds: [1]}\n'
                                              '  arm_descriptor_noise: {seeds: [1], set: {algorithm.depth: 0}}\n')
        out = os.path.join(self.tmp, 'failing')
        rc, stdout, stderr = self.slurm_campaign(path, out)
        self.assertEqual(rc, 1, stdout + stderr)
        log = os.path.join(out, 'arm_descriptor_noise', 'me', 'seed_1', 'run.log')
        self.assertIn('FAILED', stderr)
        self.assertIn(log, stderr)
        self.assertIn(os.path.join(out, 'slurm'), stderr)  # the Slurm output file
        self.assertIn('algorithm.depth', stderr)           # the end of the log
        self.assertTrue(os.path.exists(os.path.join(out, 'arm_fitness_noise', 'me', 'seed_1', 'summary.json')))
        rc, stdout, stderr = self.slurm_campaign(path, out)
        self.assertEqual(rc, 1, stdout + stderr)
        self.assertIn('2 runs (1 finished before, 0 queued or running, 1 to submit)', stdout)
        spec = load(os.path.join(out, 'slurm', self.submissions(out)[-1], 'spec.json'))
        self.assertEqual([r['label'] for r in spec['runs']], ['arm_descriptor_noise/me/seed_1'])

    def test_refusals_name_the_option(self):
        path = self.write_campaign('refused')
        out = os.path.join(self.tmp, 'refused')
        for extra, named in ((['--time', '2h'], '--time'), (['--mem', 'lots'], '--mem'),
                             (['--max-running', '0'], '--max-running'), (['--jobs', '2'], '--jobs'),
                             (['--threads', '0'], 'threads 0'), (['--runner', 'roslaunch'], 'runner roslaunch'),
                             (['--backend', 'local', '--no-wait'], '--no-wait')):
            rc, stdout, stderr = self.slurm_campaign(path, out, *extra)
            self.assertEqual(rc, 2, '%s: %s' % (extra, stdout + stderr))
            self.assertIn(named, stderr, extra)
        bad = self.write_campaign('bad_key', 'tasks: [arm_fitness_noise]\nslurm_extra: 1\n')
        rc, stdout, stderr = self.slurm_campaign(bad, out)
        self.assertEqual(rc, 2)
        self.assertIn('slurm_extra', stderr)
        unquoted = os.path.join(self.tmp, 'unquoted.yaml')
        with open(unquoted, 'w') as f:
            f.write(text(path).replace('time: "5"', 'time: 2:00:00'))
        rc, stdout, stderr = run_script('campaign.py', unquoted, '--output', out, '--eqd-run', self.eqd_run)
        self.assertEqual(rc, 2)
        self.assertIn('slurm.time', stderr)
        self.assertFalse(os.path.exists(out), 'a refused campaign must not start')
        # sbatch itself refuses an unknown partition: its message, exit 2, no submission left behind.
        rc, stdout, stderr = run_script('campaign.py', path, '--output', out, '--eqd-run', self.eqd_run,
                                        '--partition', 'no_such_partition')
        self.assertEqual(rc, 2, stdout + stderr)
        self.assertIn('sbatch refused', stderr)
        self.assertIn('partition', stderr.lower())
        self.assertEqual(self.submissions(out), [])


if __name__ == '__main__':
    unittest.main()
