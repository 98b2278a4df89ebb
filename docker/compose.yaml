# Three simulation servers on one host, reachable by name on a private
# network. `docker compose -f docker/compose.yaml up`
# A babbler spread over them joins this file once the babbler exists:
#   babbler learn --object all --server http://sim-1:50051 --server http://sim-2:50051 --server http://sim-3:50051
name: binding-affordances
x-sim: &sim
  build:
    context: ..
    dockerfile: docker/sim-server.Dockerfile
  image: binding-affordances/sim-server
  environment:
    SIM_SERVER_TOKEN: ${SIM_SERVER_TOKEN:?set SIM_SERVER_TOKEN}
    RUST_LOG: info
  restart: unless-stopped
services:
  sim-1: *sim
  sim-2: *sim
  sim-3: *sim
