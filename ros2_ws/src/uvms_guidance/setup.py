"""Install uvms_guidance: library, node executables under lib/uvms_guidance/, ament index marker."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uvms_guidance"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.xml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        # The repository's scenarios and chain library, so package://uvms_guidance/scenarios/... resolves.
        (f"share/{PACKAGE}/scenarios", glob("../../../config/scenarios/*.yaml")),
        (f"share/{PACKAGE}/chains", glob("../../../config/chains/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="UVMS motion planning maintainers",
    maintainer_email="uvms@example.org",
    description="Screw-theory inverse kinematics of underwater vehicle-manipulator systems (Davies' method, partitioning, closed-loop IK), the scenario model and scene builder, and the guidance node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'guidance_node = uvms_guidance.guidance_node:main',
        ],
    },
)
