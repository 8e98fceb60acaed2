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
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="UVMS motion planning maintainers",
    maintainer_email="uvms@example.org",
    description="The guidance node: the screw-theory tick of uvms_core over DDS.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'guidance_node = uvms_guidance.guidance_node:main',
        ],
    },
)
