from setuptools import find_packages, setup

package_name = "tmkit_planner"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="TMKit maintainers",
    maintainer_email="maintainers@tmkit.dev",
    description="The planner node.",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": [
            "planner_node = tmkit_planner.node:main",
        ],
    },
)
