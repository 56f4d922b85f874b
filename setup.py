"""ament_python package; also installs with a plain `pip install .` into a venv."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'formation_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.json')),
    ],
    install_requires=['setuptools', 'numpy', 'PyYAML'],
    zip_safe=True,
    maintainer='formation_ros developers',
    maintainer_email='formation_ros@example.com',
    description='Tracking control of multiple mobile robots, inter-robot collision-free',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'formation = formation_ros.cli:main',
            'sim = formation_ros.nodes.sim:main',
            'supervisor = formation_ros.nodes.supervisor:main',
            'world = formation_ros.nodes.world:main',
            'reference = formation_ros.nodes.reference:main',
            'follower = formation_ros.nodes.follower:main',
            'recorder = formation_ros.nodes.recorder:main',
            'live = formation_ros.nodes.live:main',
        ],
    },
)
