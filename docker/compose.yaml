# Three simulation servers and a babbler spread over them, on a private
# network. `SIM_SERVER_TOKEN=... docker compose -f docker/compose.yaml up`
# The tables land in ./results.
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
  babbler:
    build:
      context: ..
      dockerfile: docker/babbler.Dockerfile
    image: binding-affordances/babbler
    environment:
      BABBLER_TOKEN: ${SIM_SERVER_TOKEN:?set SIM_SERVER_TOKEN}
    command:
      - --server=http://sim-1:50051
      - --server=http://sim-2:50051
      - --server=http://sim-3:50051
      - learn
      - --object=all
      - --out=/results
      - --resume
    volumes:
      - ./results:/results
    depends_on:
      sim-1: {condition: service_healthy}
      sim-2: {condition: service_healthy}
      sim-3: {condition: service_healthy}
