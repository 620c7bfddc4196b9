from glob import glob

from setuptools import find_packages, setup

package_name = 'teleop_core'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['scenarios/*.yaml', 'scenarios/*.csv']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/scenarios', glob('teleop_core/scenarios/*')),
        # the command-line tools also go on PATH (install/<pkg>/bin) for users without ros2cli
        ('bin', glob('scripts/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='teleop testbed maintainers',
    maintainer_email='maintainers@teleop-testbed.org',
    description='ROS-free numerics of the delayed bilateral teleoperation testbed',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'teleop-sim = teleop_core.cli:sim_main',
            'teleop-compare = teleop_core.cli:compare_main',
            'teleop-check-gains = teleop_core.cli:check_gains_main',
            'teleop-sweep = teleop_core.cli:sweep_main',
            'teleop-benchmark = teleop_core.benchmark:main',
            'teleop-tune = teleop_core.tune:main',
        ],
    },
)
