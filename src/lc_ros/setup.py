from setuptools import find_packages, setup

package_name = "lc_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="ParetoLane developers",
    maintainer_email="dev@paretolane.example.com",
    license="Apache-2.0",
)
