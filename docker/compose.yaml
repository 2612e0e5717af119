# ParetoLane nodes as separate containers on one DDS network (the compose bridge).
#   docker compose -f docker/compose.yaml up --build
# Every `command` names an entry script of a package under src/ (tests check that).
# With ros2cli in the image, `ros2 topic echo /rsu/plan` works on the same graph.
x-paretolane: &paretolane
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: paretolane:latest
  environment:
    ROS_DOMAIN_ID: "42"
    RMW_IMPLEMENTATION: rmw_fastrtps_cpp
    PARETOLANE_DDS_PROFILE: "off"
  networks: [dds]

services:
  # The graph as separate containers on one DDS network. Start order does not matter:
  # the simulator waits (expected_subscribers) for the planner, the tracker and the recorder.
  rsu_planner:
    <<: *paretolane
    command: ["rsu_planner_node", "--ros-args", "-p", "use_sim_time:=true"]
  mpc_tracker:
    <<: *paretolane
    command: ["mpc_tracker_node", "--ros-args", "-p", "use_sim_time:=true"]
  recorder:
    <<: *paretolane
    command: ["paretolane", "record", "--out", "/runs/compose.mcap"]
    volumes: ["../runs:/runs"]
  vehicle_sim:
    <<: *paretolane
    command: ["vehicle_sim_node", "--ros-args", "-p", "expected_subscribers:=3"]
    depends_on: [rsu_planner, mpc_tracker, recorder]

networks:
  dds:
    driver: bridge
