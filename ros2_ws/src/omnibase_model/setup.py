from setuptools import find_packages, setup

package_name = 'omnibase_model'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools', 'numpy', 'scipy'],
    zip_safe=True,
    maintainer='omnibase developers',
    maintainer_email='dev@omnibase.invalid',
    description='ROS-free model of a three-omni-wheel base.',
    license='Apache-2.0',
    tests_require=['pytest'],
)
