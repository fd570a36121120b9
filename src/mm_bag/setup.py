from setuptools import find_packages, setup

package_name = 'mm_bag'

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
    description='Recorded MCAP inspection, CSV export and playback in the manner of ros2 bag',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'mm-bag = mm_bag.cli:main',
            'bag_player = mm_bag.bag_player_node:main',
        ],
    },
)
