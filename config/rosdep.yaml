# rosdep keys for the Python packages the ROS packages need that have no Debian package
# (rosdep resolves them with pip). On a full ROS 2 install:
#   echo "yaml file://$PWD/config/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-paretolane.list
#   rosdep update && rosdep install --from-paths src --ignore-src -y
# The versions the project is tested with are pinned in requirements.txt.
python3-pymoo-pip:
  ubuntu:
    pip:
      packages: [pymoo]
  debian:
    pip:
      packages: [pymoo]
python3-osqp-pip:
  ubuntu:
    pip:
      packages: [osqp]
  debian:
    pip:
      packages: [osqp]
python3-mcap-pip:
  ubuntu:
    pip:
      packages: [mcap]
  debian:
    pip:
      packages: [mcap]
python3-mcap-ros2-support-pip:
  ubuntu:
    pip:
      packages: [mcap-ros2-support]
  debian:
    pip:
      packages: [mcap-ros2-support]
python3-ray-pip:
  ubuntu:
    pip:
      packages: [ray]
  debian:
    pip:
      packages: [ray]
python3-commonroad-io-pip:
  ubuntu:
    pip:
      packages: [commonroad-io]
  debian:
    pip:
      packages: [commonroad-io]
python3-commonroad-reactive-planner-pip:
  ubuntu:
    pip:
      packages: [commonroad-reactive-planner]
  debian:
    pip:
      packages: [commonroad-reactive-planner]
