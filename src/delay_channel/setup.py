from setuptools import find_packages, setup

package_name = 'delay_channel'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='teleop testbed maintainers',
    maintainer_email='maintainers@teleop-testbed.org',
    description='Delay-injecting relay of the teleoperation testbed: applies d_m(t) master to slave and d_s(t) slave to master.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'relay = delay_channel.relay_node:main',
        ],
    },
)
