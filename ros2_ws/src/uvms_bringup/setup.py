"""Install uvms_bringup: the main job, the suite table, the composed container, the launch file and the closed loop."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uvms_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest on test/
    zip_safe=False,
    maintainer="UVMS motion planning maintainers",
    maintainer_email="uvms@example.org",
    description="Composes the UVMS suite: the main job (run_suite), the table of its nodes and their topics, "
                "the SROS2 policy made from it, the container hosting "
                "mission, guidance and sim in one process, the launch file and the ROS-free closed loop.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'run_suite = uvms_bringup.run_suite:entry_point',
            'suite_container = uvms_bringup.suite_container:main',
            'realtime_container = uvms_bringup.realtime_container:main',
            'security_policy = uvms_bringup.security_policy:entry_point',
        ],
    },
)
