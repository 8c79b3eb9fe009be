from glob import glob

from setuptools import find_packages, setup

package_name = 'omnibase_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='omnibase developers',
    maintainer_email='dev@omnibase.invalid',
    description='Launch file, one-process suite, demo and bag regeneration of omnibase.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'demo = omnibase_bringup.demo:main',
            'suite = omnibase_bringup.suite:main',
            'verify_bag = omnibase_bringup.verify_bag:main',
        ],
    },
)
