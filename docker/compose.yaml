# Three simulation servers and a babbler spread over them, on a private
# network; the tables land in $RESULTS_DIR (default docker/results), which
# must be writable by the babbler's user (uid 10001: `mkdir -p
# docker/results && sudo chown 10001 docker/results`, or set BABBLER_USER).
#
#   export SIM_SERVER_TOKEN=$(head -c 24 /dev/urandom | base64)
#   docker build -f docker/Dockerfile --target sim-server -t binding-affordances/sim-server:0.1.0 .
#   docker build -f docker/Dockerfile --target babbler -t binding-affordances/babbler:0.1.0 .
#   docker-compose -p binding-affordances -f docker/compose.yaml up --no-build --abort-on-container-exit
#
# (Compose v2 builds them itself: `docker compose -p binding-affordances -f
# docker/compose.yaml up`. The project name is given with -p: Compose v1
# refuses a top-level `name:`.)
#
# What the babbler runs: BABBLER_OBJECT (default all), BABBLER_SIM_MINUTES
# (30), BABBLER_SEED (0). `--profile tls` adds `sim-tls`, a server with TLS
# whose leaf certificate and key come from $CERTS_DIR (server.pem,
# server.key readable by uid 10001, and ca.pem for its health check); see
# docs/containers.md.
version: "3.8"

x-sim: &sim
  build:
    context: ..
    dockerfile: docker/Dockerfile
    target: sim-server
  image: binding-affordances/sim-server:${TAG:-0.1.0}
  environment:
    SIM_SERVER_TOKEN: ${SIM_SERVER_TOKEN:?set SIM_SERVER_TOKEN}
    RUST_LOG: info
  # The server's own shutdown deadline is 10 s (--shutdown-timeout).
  stop_grace_period: 15s
  restart: unless-stopped
  networks: [sim]

services:
  sim-1: *sim
  sim-2: *sim
  sim-3: *sim
  babbler:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: babbler
    image: binding-affordances/babbler:${TAG:-0.1.0}
    user: ${BABBLER_USER:-10001:10001}
    environment:
      BABBLER_TOKEN: ${SIM_SERVER_TOKEN:?set SIM_SERVER_TOKEN}
    command:
      - --server=http://sim-1:50051
      - --server=http://sim-2:50051
      - --server=http://sim-3:50051
      - learn
      - --object=${BABBLER_OBJECT:-all}
      - --sim-minutes=${BABBLER_SIM_MINUTES:-30}
      - --seed=${BABBLER_SEED:-0}
      - --out=/results
      - --resume
    volumes:
      - ${RESULTS_DIR:-./results}:/results
    networks: [sim]
    depends_on:
      sim-1: {condition: service_healthy}
      sim-2: {condition: service_healthy}
      sim-3: {condition: service_healthy}
  sim-tls:
    <<: *sim
    profiles: [tls]
    command:
      - --listen=0.0.0.0:50051
      - --tls-cert=/certs/server.pem
      - --tls-key=/certs/server.key
    environment:
      SIM_SERVER_TOKEN: ${SIM_SERVER_TOKEN:?set SIM_SERVER_TOKEN}
      SIM_SERVER_HEALTH_URL: https://localhost:50051
      SIM_SERVER_HEALTH_CA_CERT: /certs/ca.pem
      RUST_LOG: info
    volumes:
      - ${CERTS_DIR:-./certs}:/certs:ro
    ports:
      - 127.0.0.1:${SIM_TLS_PORT:-50443}:50051

networks:
  sim: {}
