# ParetoLane nodes as separate containers on one DDS network (the compose bridge), each
# with the network DDS profile (scripts/env.sh, PARETOLANE_DDS_PROFILE=network): unicast
# discovery to the listed peers, sockets on the container's own address, as on real hosts.
#   docker compose -f docker/compose.yaml up --build
# Every `command` names an entry script of a package under src/ (tests check that).
# With ros2cli in the image, `ros2 topic echo /rsu/plan` works on the same graph.
x-environment: &environment
  ROS_DOMAIN_ID: "42"
  RMW_IMPLEMENTATION: rmw_fastrtps_cpp
  PARETOLANE_DDS_PROFILE: network
  PARETOLANE_DDS_PEERS: 10.232.0.10,10.232.0.11,10.232.0.12,10.232.0.13
x-paretolane: &paretolane
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: paretolane:latest

services:
  # The graph as separate containers on one DDS network. Start order does not matter:
  # the simulator waits (expected_readers, by name) for the planner, the tracker and the recorder.
  rsu_planner:
    <<: *paretolane
    environment: {<<: *environment, PARETOLANE_DDS_ADDRESS: 10.232.0.10}
    networks: {dds: {ipv4_address: 10.232.0.10}}
    command: ["rsu_planner_node", "--ros-args", "-p", "use_sim_time:=true"]
  mpc_tracker:
    <<: *paretolane
    environment: {<<: *environment, PARETOLANE_DDS_ADDRESS: 10.232.0.11}
    networks: {dds: {ipv4_address: 10.232.0.11}}
    command: ["mpc_tracker_node", "--ros-args", "-p", "use_sim_time:=true"]
  recorder:
    <<: *paretolane
    environment: {<<: *environment, PARETOLANE_DDS_ADDRESS: 10.232.0.12}
    networks: {dds: {ipv4_address: 10.232.0.12}}
    command: ["paretolane", "record", "--out", "/runs/compose.mcap"]
    volumes: ["../runs:/runs"]
  vehicle_sim:
    <<: *paretolane
    environment: {<<: *environment, PARETOLANE_DDS_ADDRESS: 10.232.0.13}
    networks: {dds: {ipv4_address: 10.232.0.13}}
    command: ["vehicle_sim_node", "--ros-args", "-p", "expected_subscribers:=3",
              "-p", "expected_readers:=paretolane_recorder,rsu_planner,mpc_tracker"]
    depends_on: [rsu_planner, mpc_tracker, recorder]

networks:
  dds:
    driver: bridge
    ipam:
      config: [{subnet: 10.232.0.0/24}]
