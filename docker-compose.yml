# A coverage swarm as containers: one Zenoh router, the world, and as many
# robots as you scale to. Build the image first (no registry needed):
#
#   ./scripts/build-images
#   docker compose up --abort-on-container-exit        # six robots (--scale robot=N for N)
#
# Each robot container runs `robot-node --id auto` and is granted a unique id
# by the world, so replicas need no per-robot service. The run ends by itself;
# metrics.json, timeseries.csv, network.json and the plots land in
# ./runs/$RUN (default ./runs/compose).
#
# Environment (all optional):
#   SCENARIO       file name under $SWARM_CONFIGS (default paper.toml)
#   SWARM_CONFIGS  host folder mounted read-only at /configs (default ./configs)
#   SWARM_RUNS     host folder for results, mounted at /runs (default ./runs)
#   RUN            results sub-folder (default compose)
#   CLOCK          lockstep (default, deterministic) or realtime
#   START_TIMEOUT  seconds the world waits for the scenario's robots (default 60)
#   IMAGE          image to run (default coverage-swarm:latest)
#   TRANSPORT      udp (default: a real-time run's per-tick messages best
#                  effort on UDP beside TCP; PROTOCOL.md, "Two paths") or tcp
#
# Multicast scouting is off everywhere: every process connects to the router
# over an explicit TCP endpoint (tcp/router:7447).
version: "3.8"

x-swarm: &swarm
  image: ${IMAGE:-coverage-swarm:latest}
  networks: [swarm]
  stop_grace_period: 5s
  volumes:
    - ${SWARM_CONFIGS:-./configs}:/configs:ro

services:
  router:
    <<: *swarm
    command: ["swarm", "router", "--listen", "tcp/0.0.0.0:7447", "--no-multicast-scouting",
              "--transport=${TRANSPORT:-udp}"]

  world:
    <<: *swarm
    depends_on: [router]
    volumes:
      - ${SWARM_CONFIGS:-./configs}:/configs:ro
      - ${SWARM_RUNS:-./runs}:/runs
    # The view is published on the host's loopback only (VIEW_BIND widens
    # it); edits need the operator token (COVERAGE_VIEW_TOKEN, else a fresh
    # one printed in the world's `view:` line). See DEPLOY.md.
    ports:
      - "${VIEW_BIND:-127.0.0.1}:${VIEW_PORT:-8080}:8080"
    environment:
      - COVERAGE_VIEW_TOKEN=${COVERAGE_VIEW_TOKEN:-}
    command:
      - sim-world
      - --scenario=/configs/${SCENARIO:-paper.toml}
      - --clock=${CLOCK:-lockstep}
      - --out=/runs/${RUN:-compose}
      - --start-timeout=${START_TIMEOUT:-60}
      - --plots
      - --view=0.0.0.0:8080
      - --pace=${PACE:-1}
      - --mode=client
      - --connect=tcp/router:7447
      - --no-multicast-scouting
      - --transport=${TRANSPORT:-udp}

  robot:
    <<: *swarm
    depends_on: [router]
    # Six robots by default where Compose honours it (the `docker compose`
    # plugin; `docker-compose --compatibility`); --scale robot=N overrides.
    deploy:
      replicas: 6
    command:
      - robot-node
      - --id=auto
      - --scenario=/configs/${SCENARIO:-paper.toml}
      - --connect=tcp/router:7447
      - --no-multicast-scouting
      - --transport=${TRANSPORT:-udp}

networks:
  swarm: {}
