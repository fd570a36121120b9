from setuptools import find_packages, setup

package_name = 'mm_arm_ctrl'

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
    description='1 kHz singularity-free hybrid PUMA 560 controller (Ch. 4)',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'arm_controller = mm_arm_ctrl.arm_controller_node:main',
        ],
    },
)
