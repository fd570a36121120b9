from setuptools import find_packages, setup

package_name = 'mm_common'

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
    maintainer='mm_control maintainers',
    maintainer_email='maintainers@mm-control.invalid',
    description='Shared models (PUMA 560, frames, small math) and ROS helpers for the mm_control stack',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
        ],
    },
)
