# Installs the Python client `extract_qd` (src/extract_qd/: Evaluator, the protocol's signing) with
# the package: catkin_python_setup() in CMakeLists.txt reads this file. Do not run it directly.
from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=['extract_qd'], package_dir={'': 'src'}))
