from setuptools import find_packages, setup

package_name = 'teleop_master'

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
    description='Master-side controller node of the teleoperation testbed (proposed adaptive P+d or a baseline).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'master_controller = teleop_master.master_node:main',
        ],
    },
)
