from glob import glob

from setuptools import find_packages, setup

package_name = "vehicle_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["config/*.yaml", "config/sumo/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob(package_name + "/config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="ParetoLane developers",
    maintainer_email="dev@paretolane.example.com",
    license="Apache-2.0",
    entry_points={"console_scripts": ["vehicle_sim_node = vehicle_sim.node:main"]},
)
