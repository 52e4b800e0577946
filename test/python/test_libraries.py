#!/usr/bin/env python3
"""What the built libraries link (issue 16): libextract_qd_core.so needs only the C and C++
runtimes and yaml-cpp (Eigen is headers), eqd_run never maps libtorch, the `pga` variation is
loaded only when a configuration asks for it, with an error naming the key when it cannot be,
and of the core's headers only config_yaml.hpp includes yaml-cpp.

Runs under catkin_add_nosetests (catkin_make run_tests) or directly:
    /usr/bin/python3 -m unittest discover -s test/python -p test_libraries.py
It needs a built eqd_run, found the way campaign.py finds it.
"""
import os
import re
import subprocess
import sys
import tempfile
import unittest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, 'scripts'))
import campaign  # noqa: E402

# Direct dependencies the core may have: glibc's pieces, the C++ runtime, yaml-cpp.
CORE_ALLOWED = re.compile(r'^(libc|libm|libdl|libpthread|librt|libstdc\+\+|libgcc_s|libyaml-cpp|ld-linux.*)\.so')
TORCH = re.compile(r'^(libtorch|libc10|libopenblas|libgomp|libprotobuf|libopencv)')
MUJOCO = re.compile(r'^libmujoco')


def ldd(path):
    """Every shared library the loader maps for `path`: {soname: resolved path or ''}."""
    out = subprocess.run(['ldd', path], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         universal_newlines=True, check=True).stdout
    found = {}
    for line in out.splitlines():
        m = re.match(r'\s*(\S+)(?: => (\S+))?', line)
        if m:
            found[os.path.basename(m.group(1))] = m.group(2) or ''
    return found


def needed(path):
    """DT_NEEDED entries of `path` (its direct dependencies)."""
    out = subprocess.run(['readelf', '-d', path], stdout=subprocess.PIPE, universal_newlines=True,
                         check=True).stdout
    return re.findall(r'\(NEEDED\)\s+Shared library: \[([^\]]+)\]', out)


def matching(pattern, names):
    return sorted(n for n in names if pattern.match(n))


class LibrariesTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.eqd_run = campaign.find_eqd_run()
        cls.run_libraries = ldd(cls.eqd_run)
        cls.core = cls.run_libraries.get('libextract_qd_core.so', '')
        if not cls.core:
            raise AssertionError('eqd_run does not link libextract_qd_core.so: ' + ', '.join(cls.run_libraries))
        cls.pg = os.path.join(os.path.dirname(cls.core), 'libextract_qd_pg.so')

    def test_the_detectors_see_torch_and_mujoco_where_they_are(self):
        # Without this, a parser that found nothing would pass every test below.
        self.assertTrue(os.path.isfile(self.pg), self.pg + ' is not built beside the core')
        self.assertTrue(matching(TORCH, ldd(self.pg)), 'ldd of libextract_qd_pg.so shows no libtorch')
        tasks = self.run_libraries.get('libextract_qd_tasks.so', '')
        self.assertTrue(tasks, 'eqd_run does not link libextract_qd_tasks.so')
        self.assertTrue(matching(MUJOCO, needed(tasks)), 'libextract_qd_tasks.so does not need libmujoco')

    def test_core_needs_only_the_runtimes_and_yaml_cpp(self):
        direct = needed(self.core)
        self.assertIn('libyaml-cpp.so', ' '.join(direct))
        extra = [n for n in direct if not CORE_ALLOWED.match(n)]
        self.assertEqual(extra, [], 'libextract_qd_core.so needs more than Eigen and yaml-cpp')
        everything = ldd(self.core)
        self.assertEqual(matching(TORCH, everything), [], 'libextract_qd_core.so maps libtorch')
        self.assertEqual(matching(MUJOCO, everything), [], 'libextract_qd_core.so maps MuJoCo')

    def test_core_headers_are_free_of_yaml_but_for_the_loaders(self):
        # The plain structs (config.hpp, algorithm.hpp, ...) compile without yaml-cpp; only
        # config_yaml.hpp, which reads them, includes it.
        folder = os.path.join(REPO, 'include', 'extract_qd', 'core')
        including = []
        for name in sorted(os.listdir(folder)):
            if name.endswith('.hpp'):
                with open(os.path.join(folder, name)) as header:
                    if '<yaml-cpp/' in header.read():
                        including.append(name)
        self.assertEqual(including, ['config_yaml.hpp'])

    def test_eqd_run_does_not_map_torch(self):
        self.assertEqual(matching(TORCH, self.run_libraries), [], 'eqd_run maps libtorch or its dependencies')
        self.assertNotIn('libextract_qd_pg.so', self.run_libraries)

    def run_eqd(self, *args, **env):
        with tempfile.TemporaryDirectory(prefix='eqd_libraries_test_') as out:
            proc = subprocess.run([self.eqd_run, '--output', out, '--threads', '1', '--quiet'] + list(args),
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True,
                                  env=dict(os.environ, **env), timeout=300)
        return proc.returncode, proc.stderr

    WALKER_PGA = ['--task', 'walker', '--algorithm', 'pga_me', '--generations', '2', '--sampling-size', '8',
                  '--reevaluations', '1', '--set', 'algorithm.variation.policy_gradient.batch_size=4',
                  '--set', 'algorithm.variation.policy_gradient.critic_training_steps=2',
                  '--set', 'algorithm.variation.policy_gradient.pg_training_steps=2']

    def test_pga_loads_the_learner_on_demand(self):
        code, err = self.run_eqd(*self.WALKER_PGA, LD_DEBUG='files')
        self.assertEqual(code, 0, err[-3000:])
        loaded = re.search(r'file=\S*libextract_qd_pg\.so \[0\];\s+dynamically loaded by', err)
        self.assertTrue(loaded, 'LD_DEBUG=files shows no dlopen of libextract_qd_pg.so')

    def test_a_missing_learner_names_the_key_and_the_library(self):
        code, err = self.run_eqd(*self.WALKER_PGA, EXTRACT_QD_PG_LIBRARY='/nonexistent/libextract_qd_pg.so')
        self.assertEqual(code, 1, err)
        self.assertIn("config key 'algorithm.variation.type': pga needs libextract_qd_pg.so", err)
        self.assertIn('/nonexistent/libextract_qd_pg.so', err)
        self.assertIn('EXTRACT_QD_PG_LIBRARY', err)

    def test_other_presets_run_without_the_learner(self):
        code, err = self.run_eqd('--task', 'arm_fitness_noise', '--algorithm', 'eme', '--generations', '2',
                                 '--sampling-size', '64', EXTRACT_QD_PG_LIBRARY='/nonexistent/libextract_qd_pg.so')
        self.assertEqual(code, 0, err)


if __name__ == '__main__':
    unittest.main()
