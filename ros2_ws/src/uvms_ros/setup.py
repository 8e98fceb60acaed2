"""Install uvms_ros: the ROS helpers every node of the suite shares, the Fast DDS profile, ament index marker."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uvms_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.xml")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest on test/
    zip_safe=False,
    maintainer="UVMS motion planning maintainers",
    maintainer_email="uvms@example.org",
    description="ROS helpers every node of the UVMS suite shares: topic names and QoS, counting nodes, diagnostics, "
                "the start gate, node runners and the suite's Fast DDS profile.",
    license="Apache-2.0",
)
