"""ament_python package setup: the same file serves `colcon build` and `pip install`."""

from glob import glob
import os

from setuptools import find_packages, setup

PACKAGE = 'model_aided_nav'


def share(*patterns):
    """Return (install dir, files) pairs for data files under share/<package>/, by folder."""
    by_dir = {}
    for pattern in patterns:
        for path in sorted(glob(pattern, recursive=True)):
            if os.path.isfile(path):
                by_dir.setdefault(os.path.dirname(path), []).append(path)
    return [(os.path.join('share', PACKAGE, d), files) for d, files in sorted(by_dir.items())]


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(include=[PACKAGE, PACKAGE + '.*', 'msg_adapters', 'msg_adapters.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ] + share('config/**/*.yaml', 'launch/*.py', 'models/*.npz'),
    install_requires=['setuptools'],
    # Training the surge networks (the vehicle needs only numpy): the CPU build, pinned.
    extras_require={'train': ['torch==2.13.0']},
    zip_safe=True,
    maintainer='model_aided_nav developers',
    maintainer_email='dev@model-aided-nav.local',
    description='Model-aided inertial navigation for AUVs (ROS 2 Jazzy).',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'model-aided-nav = model_aided_nav.tools.cli:main',
            'fusion_node = model_aided_nav.nodes.fusion_node:main',
            'ins_node = model_aided_nav.nodes.ins_node:main',
            'vehicle_model_node = model_aided_nav.nodes.vehicle_model_node:main',
            'surge_estimator_node = model_aided_nav.nodes.surge_estimator_node:main',
            'aiding_switch_node = model_aided_nav.nodes.aiding_switch_node:main',
            'nav_bringup = model_aided_nav.nodes.nav_bringup:main',
        ],
    },
)
