"""Install uvms_sim: library, node executables under lib/uvms_sim/, ament index marker."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uvms_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        # The dynamic-plant parameter sets (uvms_sim.dynamics.parameters.default_plant_file).
        (f"share/{PACKAGE}/plants", glob("plants/*.yaml")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest on test/
    zip_safe=False,
    maintainer="UVMS motion planning maintainers",
    maintainer_email="uvms@example.org",
    description=("Simulated UVMS plant standing in for thrusters and arm actuators, "
                 "publishing joint states and the simulation clock."),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'sim_node = uvms_sim.sim_node:main',
        ],
    },
)
