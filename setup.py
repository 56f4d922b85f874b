"""ament_python package; also installs with a plain `pip install .` into a venv."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'formation_ros'
# the node executables: `ros2 run formation_ros <exe>` finds them in lib/formation_ros/ of a
# colcon install (the data files below); a pip install puts formation-<exe> on the PATH
NODES = ['sim', 'supervisor', 'world', 'reference', 'follower', 'recorder', 'live']

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.json')),
        ('lib/' + package_name, [f'bin/{exe}' for exe in NODES]),
    ],
    # what the installed code imports (rclpy and the message packages come from ROS 2:
    # package.xml); the engine's compiler and cluster and the tests' tools are extras
    install_requires=['setuptools', 'numpy', 'PyYAML', 'mcap', 'rosbags', 'tqdm', 'matplotlib'],
    extras_require={
        'engine': ['numba', 'dask[distributed]'],
        'live': ['foxglove-sdk'],
        'test': ['pytest', 'hypothesis', 'mcap-ros2-support', 'quadprog', 'websockets', 'ruff'],
    },
    zip_safe=True,
    maintainer='formation_ros developers',
    maintainer_email='formation_ros@example.com',
    description='Tracking control of multiple mobile robots, inter-robot collision-free',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        # on PATH after `pip install .`: prefixed, so that no other tool is shadowed
        'console_scripts': ['formation = formation_ros.cli:main'] + [
            f'formation-{exe} = formation_ros.nodes.{exe}:main' for exe in NODES],
    },
)
