"""ament_python package setup: works under `colcon build` and a plain `pip install .`.

Both put the node executable at ``<prefix>/lib/rover_kinoplan/planner_node`` (what
``ros2 run`` executes) and the package share files at ``<prefix>/share/rover_kinoplan/``.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'rover_kinoplan'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    package_data={PACKAGE: ['scenarios/data/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/params', glob('params/*.yaml')),
        (f'share/{PACKAGE}/msg_config', glob('msg_config/*')),
        (f'share/{PACKAGE}/scenarios', glob(f'{PACKAGE}/scenarios/data/*')),
        (f'lib/{PACKAGE}', ['scripts/planner_node', 'scripts/rover-kinoplan']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='rover_kinoplan developers',
    maintainer_email='dev@rover-kinoplan.invalid',
    description='Kinodynamic motion planner for all-terrain wheeled rovers (ROS 2 Jazzy).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'rover-kinoplan = rover_kinoplan.cli:main',
        ],
    },
)
