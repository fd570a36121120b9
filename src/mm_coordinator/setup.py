from setuptools import find_packages, setup

package_name = 'mm_coordinator'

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
    maintainer='mm_control maintainers',
    maintainer_email='maintainers@mm-control.invalid',
    description='Event-based coordination: motion reference s, EE and base references, teleop (Ch. 5)',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'coordinator = mm_coordinator.coordinator_node:main',
            'joy_device = mm_coordinator.joy_device:main',
        ],
    },
)
