# ParetoLane on the official ROS 2 Jazzy image: apt gives rclpy, ros2cli and rosbag2
# with its MCAP storage plugin; pip adds the pinned non-ROS requirements.
# Build from the repository root:   docker build -f docker/Dockerfile -t paretolane .
# (No Docker engine runs on the development machines of this project; see README.)
FROM ros:jazzy-ros-base

RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-pip python3-colcon-common-extensions \
        ros-jazzy-rosbag2-storage-mcap ros-jazzy-visualization-msgs ros-jazzy-nav-msgs \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /paretolane
COPY requirements.in requirements-peers.txt ./
# Same pins as requirements.in, less what the ROS image provides through apt
# (ros-jazzy-* wheels, colcon, catkin_pkg); then the peers' CommonRoad stack as
# scripts/setup.sh installs it (--no-deps: requirements-peers.txt says why).
RUN grep -vE '^(ros-jazzy-|colcon-|catkin-pkg)' requirements.in \
      | pip3 install --no-cache-dir --break-system-packages -r /dev/stdin \
    && pip3 install --no-cache-dir --break-system-packages --no-deps -r requirements-peers.txt
ENV PROTOCOL_BUFFERS_PYTHON_IMPLEMENTATION=python

COPY src ./src
COPY config ./config
RUN . /opt/ros/jazzy/setup.sh \
    && mkdir -p ros_ws && cd ros_ws && colcon build --base-paths ../src

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["paretolane", "--help"]
