"""ament_python build: ``colcon build`` installs the executables where ``ros2 run`` looks."""

from glob import glob

from setuptools import find_packages, setup

package_name = "whole_body_control"

setup(
    name=package_name,
    version="0.2.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.json")),
        ("share/" + package_name + "/config/scenarios", glob("config/scenarios/*.yaml")),
        ("share/" + package_name + "/config/robots",
         glob("config/robots/*.yaml") + glob("config/robots/*.urdf") + glob("config/robots/*.xml")),
        ("share/" + package_name + "/urdf", glob("urdf/*.urdf")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    # Everything but ROS itself, which comes with the ROS install (or requirements.txt's PyPI
    # wheels), so that colcon on a ROS machine is not disturbed.  The lower bounds are what
    # Jazzy's Ubuntu 24.04 ships (requirements-jazzy.txt); the upper ones are not set.
    install_requires=[
        "setuptools",
        "numpy>=1.26",
        "numba>=0.58",
        "pyyaml>=6.0",
        "scipy>=1.11",
        "ruckig>=0.12",
        "rosbags>=0.10",
        "mcap>=1.1",
        "matplotlib>=3.6",
        "pillow>=10.0",
        "tqdm>=4.64",
        "daqp>=0.6",
    ],
    # study/tune --scheduler: a Dask cluster instead of the local process pool.
    extras_require={"cluster": ["dask>=2024.1", "distributed>=2024.1"],
                    # robots described in MJCF (URDF needs nothing more)
                    "mujoco": ["mujoco-core>=3.2"]},
    zip_safe=False,  # numba caches compiled kernels next to the source
    maintainer="whole_body_control maintainers",
    maintainer_email="maintainers@whole-body-control.invalid",
    description="Whole-body control of a nonholonomic mobile manipulator with dual quaternions",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            "controller = whole_body_control.tools.entry:controller",
            "kinematic_robot = whole_body_control.tools.entry:kinematic_robot",
            "mujoco_robot = whole_body_control.tools.entry:mujoco_robot",
            "goal_publisher = whole_body_control.tools.entry:goal_publisher",
            "recorder = whole_body_control.tools.entry:recorder",
            "visualizer = whole_body_control.tools.entry:visualizer",
            "replay = whole_body_control.tools.entry:replay",
            "param = whole_body_control.tools.entry:param",
            "experiment = whole_body_control.tools.entry:experiment",
            "simulate = whole_body_control.tools.entry:simulate",
            "study = whole_body_control.tools.entry:study",
            "tune = whole_body_control.tools.entry:tune",
            "repair_bag = whole_body_control.tools.entry:repair_bag",
            "report = whole_body_control.tools.entry:report",
            "urdf = whole_body_control.tools.entry:urdf",
            "add_tf = whole_body_control.tools.entry:add_tf",
        ],
    },
)
