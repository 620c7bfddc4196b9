from setuptools import find_packages, setup

package_name = 'plant_sim'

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
    description='Simulated master and slave arms for the teleoperation testbed: integrates both arms (RK4), models the operator and environment forces, publishes joint states, wrenches and /clock.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'plant_sim = plant_sim.plant_node:main',
        ],
    },
)
