from setuptools import find_packages, setup

package_name = 'omnibase_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', ['config/fastdds.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='omnibase developers',
    maintainer_email='dev@omnibase.invalid',
    description='ROS plumbing shared by the omnibase nodes.',
    license='Apache-2.0',
)
