from setuptools import find_packages, setup

package_name = 'teleop_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['fastdds_profile.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='teleop testbed maintainers',
    maintainer_email='maintainers@teleop-testbed.org',
    description='ROS 2 glue shared by the teleoperation testbed nodes',
    license='Apache-2.0',
)
