"""Install uvms_mission: library, node executables under lib/uvms_mission/, ament index marker."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uvms_mission"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.json")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest", "hypothesis"]},  # colcon test runs pytest on test/
    zip_safe=False,
    maintainer="UVMS motion planning maintainers",
    maintainer_email="uvms@example.org",
    description=("Task trajectories and operating-state machine of UVMS interventions, "
                 "the mission node, the scene view, the recorder and the run review."),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'mission_node = uvms_mission.mission_node:main',
            'recorder_node = uvms_mission.recorder_node:main',
            'scene_view_node = uvms_mission.scene_view_node:main',
            'live_server_node = uvms_mission.live_server_node:main',
            'review = uvms_mission.review_cli:main',
        ],
    },
)
