"""Install uvms_core: the pure-Python core (no rclpy), the scenarios and the chain library, ament index marker."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uvms_core"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        # The scenarios and the chain library, so package://uvms_core/scenarios/... resolves.
        (f"share/{PACKAGE}/scenarios", glob("scenarios/*.yaml")),
        (f"share/{PACKAGE}/chains", glob("chains/*.yaml")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest", "hypothesis"]},  # colcon test runs pytest on test/
    zip_safe=False,
    maintainer="UVMS motion planning maintainers",
    maintainer_email="uvms@example.org",
    description="Pure-Python core of the UVMS suite, without rclpy: screw kinematics (Davies' method, partitioning, "
                "closed-loop IK), the scenario model and scene builder, lockstep arithmetic, reconfiguration, guard "
                "signals and the guidance tick.",
    license="Apache-2.0",
)
