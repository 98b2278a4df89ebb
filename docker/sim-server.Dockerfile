# The simulation server. Build from the repository's root:
#   docker build -f docker/sim-server.Dockerfile -t binding-affordances/sim-server .
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release -p sim-server --bin sim-server

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 sim
COPY --from=build /src/target/release/sim-server /usr/local/bin/sim-server
USER sim
EXPOSE 50051
# Listening beyond loopback is a choice: inside a container it is the only
# way to be reached. Set SIM_SERVER_TOKEN (and mount a certificate for TLS).
ENTRYPOINT ["sim-server", "--listen", "0.0.0.0:50051"]
HEALTHCHECK --interval=10s --timeout=3s --retries=3 \
  CMD ["sim-server", "health", "--server", "http://127.0.0.1:50051"]
