# The images of binding-affordances: `sim-server` (the simulation server)
# and `babbler` (the learner), from one builder stage. Build from the
# repository's root with BuildKit:
#
#   DOCKER_BUILDKIT=1 docker build -f docker/Dockerfile --target sim-server -t binding-affordances/sim-server .
#   DOCKER_BUILDKIT=1 docker build -f docker/Dockerfile --target babbler    -t binding-affordances/babbler .
#
# Build arguments:
#   RUST_IMAGE     the builder's base (a Rust toolchain with a C compiler)
#   RUNTIME_IMAGE  the base the runtime files are gathered from (Debian)
#   BINARIES       `build` (compile here, the default) or `prebuilt` (take
#                  `sim-server` and `babbler` from the root of the build
#                  context, as scripts/containers.sh does with binaries
#                  already compiled on the host for the same Debian)
#   VERSION        the version the OCI labels give
#
# A build that fetches crates through a proxy with its own CA gives the CA
# bundle as a secret; it is mounted for the build step only and never kept
# in a layer:
#   docker build --secret id=cacerts,src=/etc/ssl/certs/ca-certificates.crt ...
#
# The runtime images start from scratch: the binary, the shared libraries
# it links (glibc, libgcc_s, libm) and nothing else. The binaries never read
# a system CA store (TLS trusts only the certificate given with --ca-cert),
# so none is installed; there is no shell and no package manager.
ARG RUST_IMAGE=rust:1.95-bookworm
ARG RUNTIME_IMAGE=debian:bookworm-slim
ARG BINARIES=build

# --- the binaries, compiled ---------------------------------------------------
FROM ${RUST_IMAGE} AS build
WORKDIR /src
COPY . .
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    --mount=type=secret,id=cacerts \
    set -eu; \
    if [ -s /run/secrets/cacerts ]; then export CARGO_HTTP_CAINFO=/run/secrets/cacerts; fi; \
    cargo build --release --locked -p sim-server -p babbler; \
    mkdir -p /out; \
    cp target/release/sim-server target/release/babbler /out/; \
    strip /out/sim-server /out/babbler

# --- the binaries, prebuilt (the build context holds them) -----------------------
FROM ${RUNTIME_IMAGE} AS prebuilt
COPY sim-server babbler /out/

FROM ${BINARIES} AS binaries

# --- each image's root: the binary and the libraries it links ------------------
FROM ${RUNTIME_IMAGE} AS gather
COPY --from=binaries /out/ /out/
RUN set -eu; \
    for b in sim-server babbler; do \
      root=/roots/$b; \
      mkdir -p $root/usr/local/bin $root/tmp; \
      cp /out/$b $root/usr/local/bin/; \
      for lib in $(ldd /out/$b | grep -o '/[^ ]*'); do \
        mkdir -p $root$(dirname $lib); cp -L $lib $root$lib; \
      done; \
      chmod 1777 $root/tmp; \
    done; \
    mkdir -p /roots/babbler/results; \
    chown 10001:10001 /roots/babbler/results; \
    printf 'sim:x:10001:10001::/tmp:/nonexistent\n' > /etc/passwd.sim; \
    for b in sim-server babbler; do \
      mkdir -p /roots/$b/etc; \
      cp /etc/passwd.sim /roots/$b/etc/passwd; \
      printf 'sim:x:10001:\n' > /roots/$b/etc/group; \
    done

# --- the simulation server ----------------------------------------------------
FROM scratch AS sim-server
ARG VERSION=0.1.0
LABEL org.opencontainers.image.title="binding-affordances sim-server" \
      org.opencontainers.image.description="The simulated CRS A251-like arm, seven objects and exploratory behaviors, served over gRPC" \
      org.opencontainers.image.source="https://github.com/binding-affordances/binding-affordances" \
      org.opencontainers.image.version="${VERSION}" \
      org.opencontainers.image.licenses="MIT"
COPY --from=gather /roots/sim-server/ /
USER 10001:10001
EXPOSE 50051
# Frames in mappings of their own, given back when freed (the server would
# otherwise start itself again with this setting: see its main.rs).
ENV GLIBC_TUNABLES=glibc.malloc.mmap_threshold=131072
# Listening beyond loopback is a choice: inside a container it is the only
# way to be reached. Set SIM_SERVER_TOKEN (and mount a certificate for TLS:
# --tls-cert/--tls-key, with SIM_SERVER_HEALTH_URL=https://localhost:50051
# and SIM_SERVER_HEALTH_CA_CERT for the health check).
ENTRYPOINT ["/usr/local/bin/sim-server"]
CMD ["--listen", "0.0.0.0:50051"]
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=2s --timeout=3s --retries=3 \
  CMD ["/usr/local/bin/sim-server", "health"]

# --- the babbler --------------------------------------------------------------
FROM scratch AS babbler
ARG VERSION=0.1.0
LABEL org.opencontainers.image.title="binding-affordances babbler" \
      org.opencontainers.image.description="The babbler: learns affordance tables over sim-servers (or an embedded one)" \
      org.opencontainers.image.source="https://github.com/binding-affordances/binding-affordances" \
      org.opencontainers.image.version="${VERSION}" \
      org.opencontainers.image.licenses="MIT"
COPY --from=gather /roots/babbler/ /
USER 10001:10001
WORKDIR /results
STOPSIGNAL SIGTERM
# Give --server flags (and BABBLER_TOKEN); with none it embeds a server.
ENTRYPOINT ["/usr/local/bin/babbler"]
CMD ["learn", "--object", "all", "--out", "/results"]
