from glob import glob

from setuptools import find_packages, setup

package_name = 'omnibase_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='omnibase developers',
    maintainer_email='dev@omnibase.invalid',
    description='MCAP recorder, replay and analysis for omnibase.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = omnibase_bag.recorder_node:main',
            'replay = omnibase_bag.replay:main',
            'analyze = omnibase_bag.analyze:main',
            'repair = omnibase_bag.repair:main',
            'live_view = omnibase_bag.live_view:main',
            'identify = omnibase_bag.identify_cli:main',
        ],
    },
)
