"""Install uvms_bridge: mapping library, bridge and fake-controller executables, configs, example scenario."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uvms_bridge"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        # The example robot's scenario, so package://uvms_bridge/scenarios/... resolves.
        (f"share/{PACKAGE}/scenarios", glob("scenarios/*.yaml")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest on test/
    zip_safe=False,
    maintainer="UVMS motion planning maintainers",
    maintainer_email="uvms@example.org",
    description="Bridge between the suite's references and real vehicle/arm controllers, with a fake controller.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "bridge_node = uvms_bridge.bridge_node:main",
            "fake_controller = uvms_bridge.fake_controller:main",
        ],
    },
)
