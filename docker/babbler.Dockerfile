# The babbler. Build from the repository's root:
#   docker build -f docker/babbler.Dockerfile -t binding-affordances/babbler .
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release -p babbler --bin babbler

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 babbler && mkdir /results && chown babbler /results
COPY --from=build /src/target/release/babbler /usr/local/bin/babbler
USER babbler
WORKDIR /results
# Give --server flags (and BABBLER_TOKEN); with none it embeds a server.
ENTRYPOINT ["babbler"]
CMD ["learn", "--object", "all", "--out", "/results"]
