"""For catkin only (catkin_python_setup() in CMakeLists.txt): the Python package in python/telemoma.

pip does not use this file: `pip install .` builds with scikit-build-core (pyproject.toml).
"""

from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import find_packages, setup

setup(**generate_distutils_setup(packages=find_packages("python"), package_dir={"": "python"}))
