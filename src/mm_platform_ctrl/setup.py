from setuptools import find_packages, setup

package_name = 'mm_platform_ctrl'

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
    description='Non-time-based base tracking (Ch. 2-3) and base reference/force modes (Ch. 5-6)',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'platform_controller = mm_platform_ctrl.platform_controller_node:main',
        ],
    },
)
