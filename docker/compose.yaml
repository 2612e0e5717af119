# ParetoLane nodes as separate containers on one DDS network (the compose bridge).
#   docker compose -f docker/compose.yaml up --build
# Every `command` names an entry script of a package under src/ (tests check that).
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
  # Until the node graph lands, the compose graph is the smoke pair across two
  # containers; planner, simulator and tracker services join with their nodes.
  smoke-talker:
    <<: *paretolane
    command: ["paretolane", "smoke", "talk", "--duration", "60"]
  smoke-listener:
    <<: *paretolane
    command: ["paretolane", "smoke", "listen", "--out", "/tmp/received.json"]
    depends_on: [smoke-talker]

networks:
  dds:
    driver: bridge
