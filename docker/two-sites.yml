# One swarm over two sites — two Docker networks standing for two hosts —
# each with its own Zenoh router; the routers are linked over a third
# network (the backbone). Robots talk only to their site's router; the world
# runs at site A. Build the image first (./scripts/build-images), then:
#
#   docker compose -f docker/two-sites.yml up --scale robot-a=3 --scale robot-b=3 \
#       --abort-on-container-exit
#
# Environment as in docker-compose.yml (SCENARIO, SWARM_CONFIGS, SWARM_RUNS,
# RUN, CLOCK, START_TIMEOUT, IMAGE); paths are relative to this file's folder.
version: "3.8"

x-swarm: &swarm
  image: ${IMAGE:-coverage-swarm:latest}
  stop_grace_period: 5s
  volumes:
    - ${SWARM_CONFIGS:-../configs}:/configs:ro

services:
  router-a:
    <<: *swarm
    networks: [site-a, backbone]
    command: ["swarm", "router", "--listen", "tcp/0.0.0.0:7447", "--no-multicast-scouting"]

  router-b:
    <<: *swarm
    networks: [site-b, backbone]
    depends_on: [router-a]
    command: ["swarm", "router", "--listen", "tcp/0.0.0.0:7447",
              "--connect", "tcp/router-a:7447", "--no-multicast-scouting"]

  world:
    <<: *swarm
    networks: [site-a]
    depends_on: [router-a]
    volumes:
      - ${SWARM_CONFIGS:-../configs}:/configs:ro
      - ${SWARM_RUNS:-../runs}:/runs
    command:
      - sim-world
      - --scenario=/configs/${SCENARIO:-paper.toml}
      - --clock=${CLOCK:-lockstep}
      - --out=/runs/${RUN:-two-sites}
      - --start-timeout=${START_TIMEOUT:-60}
      - --plots
      - --mode=client
      - --connect=tcp/router-a:7447
      - --no-multicast-scouting

  robot-a:
    <<: *swarm
    networks: [site-a]
    depends_on: [router-a]
    command: ["robot-node", "--id=auto", "--scenario=/configs/${SCENARIO:-paper.toml}",
              "--connect=tcp/router-a:7447", "--no-multicast-scouting"]

  robot-b:
    <<: *swarm
    networks: [site-b]
    depends_on: [router-b]
    command: ["robot-node", "--id=auto", "--scenario=/configs/${SCENARIO:-paper.toml}",
              "--connect=tcp/router-b:7447", "--no-multicast-scouting"]

networks:
  site-a: {}
  site-b: {}
  backbone: {}
