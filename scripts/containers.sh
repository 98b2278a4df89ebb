#!/usr/bin/env bash
# The container test: the images of docker/Dockerfile built and run for real.
#
#   bash scripts/containers.sh                # images from binaries already built (target/debug)
#   bash scripts/containers.sh --from-source  # the full multi-stage build, inside the builder image
#
# It uses the Docker daemon that answers on DOCKER_HOST (or the default
# socket) and touches nothing else of it beyond what it makes (containers,
# networks and images tagged :test, removed at the end). Only under CI=true
# and as root, when no daemon answers, it installs Debian's docker.io and
# starts a daemon of its own in a temporary data root (no bridge, no
# firewall rules), and stops it by its PID at the end.
#
# Checks: the Kubernetes manifests validate offline; (a) the server container is healthy, refuses a wrong token and
# serves a Step to a client on the host, and a server with TLS serves a
# client that trusts its CA; (b) docker-compose runs three servers and a
# babbler over them, whose table equals, entry for entry, a native run's
# with the same seed and as many servers; (c) `docker kill -s TERM` ends the
# server by itself (exit code 0) within its shutdown deadline.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

from_source=0
case "${1:-}" in
  "") ;;
  --from-source) from_source=1 ;;
  *) echo "usage: bash scripts/containers.sh [--from-source]" >&2; exit 2 ;;
esac

step() { printf '\n==> %s\n' "$*"; }
fail() { echo "containers: $*" >&2; exit 1; }
now_ms() { date +%s%3N; }
script_start=$(now_ms)

W=$(mktemp -d /tmp/binding-affordances-containers.XXXXXX)
TOKEN=container-test-$(od -An -N8 -tx8 /dev/urandom | tr -d ' ')
TAG=test
PROJECT=ba-containers-$$
own_daemon=""
native_pids=()

# Debian's CLI has BuildKit; an older one earlier on PATH may not.
if [ -x /usr/bin/docker ]; then DOCKER=/usr/bin/docker; else DOCKER=$(command -v docker || true); fi

cleanup() {
  set +e
  for p in "${native_pids[@]}"; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
  if [ -n "$DOCKER" ] && $DOCKER info >/dev/null 2>&1; then
    if command -v docker-compose >/dev/null; then
      SIM_SERVER_TOKEN=x docker-compose -p "$PROJECT" -f docker/compose.yaml --profile tls down -v >/dev/null 2>&1
    fi
    $DOCKER rm -f "$PROJECT-server" "$PROJECT-tls" >/dev/null 2>&1
    $DOCKER network rm "$PROJECT-net" >/dev/null 2>&1
    if [ -z "$own_daemon" ]; then
      $DOCKER rmi binding-affordances/sim-server:$TAG binding-affordances/babbler:$TAG >/dev/null 2>&1
    fi
  fi
  if [ -n "$own_daemon" ]; then
    kill "$own_daemon" 2>/dev/null
    while kill -0 "$own_daemon" 2>/dev/null; do sleep 0.2; done
    # Whatever the daemon left mounted under its root.
    grep -o " $W[^ ]*" /proc/mounts | sort -r | xargs -r -n1 umount -l 2>/dev/null
  fi
  rm -rf "$W"
}
trap cleanup EXIT

# --- the Kubernetes manifests, offline ---------------------------------------------
step "Kubernetes manifests against the schemas of 1.29 and 1.33 (kubernetes-validate, strict)"
python3 -m venv "$W/venv"
"$W/venv/bin/pip" install --quiet --disable-pip-version-check kubernetes-validate
for version in 1.29.0 1.33.0; do
  "$W/venv/bin/kubernetes-validate" --strict --quiet -k "$version" docker/k8s/*.yaml \
    || fail "the manifests do not validate for Kubernetes $version"
done
echo "$(ls docker/k8s/*.yaml | wc -l) manifests, $(grep -c '^kind:' docker/k8s/*.yaml | awk -F: '{n += $2} END {print n}') resources: valid for 1.29 and 1.33"

# --- a daemon -----------------------------------------------------------------
step "docker daemon"
need_packages=()
[ -n "$DOCKER" ] || need_packages+=(docker.io)
command -v docker-compose >/dev/null || need_packages+=(docker-compose)
command -v openssl >/dev/null || need_packages+=(openssl)
if [ -n "$DOCKER" ] && $DOCKER info >/dev/null 2>&1; then
  echo "using the daemon at ${DOCKER_HOST:-the default socket}"
elif [ "${CI:-}" = true ] && [ "$(id -u)" = 0 ]; then
  need_packages+=(docker.io debootstrap)
else
  fail "no Docker daemon answers on ${DOCKER_HOST:-the default socket}; start one (or set DOCKER_HOST). This script starts its own only under CI=true, as root."
fi
if ! $DOCKER image inspect debian:bookworm-slim >/dev/null 2>&1 && ! command -v debootstrap >/dev/null; then
  need_packages+=(debootstrap)
fi
if [ ${#need_packages[@]} -gt 0 ]; then
  [ "${CI:-}" = true ] && [ "$(id -u)" = 0 ] || fail "missing: ${need_packages[*]} (install them; this script installs packages only under CI=true, as root)"
  echo "installing ${need_packages[*]}"
  t=$(now_ms)
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -qq --no-install-recommends "${need_packages[@]}" >"$W/apt.log" 2>&1 || {
    apt-get update -qq >>"$W/apt.log" 2>&1
    apt-get install -y -qq --no-install-recommends "${need_packages[@]}" >>"$W/apt.log" 2>&1 || { cat "$W/apt.log" >&2; fail "apt-get install failed"; }
  }
  echo "installed in $(( ($(now_ms) - t) / 1000 )) s"
  DOCKER=/usr/bin/docker
fi
if ! $DOCKER info >/dev/null 2>&1; then
  t=$(now_ms)
  # No bridge, no NAT, no firewall rules: nothing is left behind. Builds
  # use the host's network; containers talk on user-defined networks and
  # the host reaches them through published ports.
  dockerd --storage-driver=overlay2 --data-root="$W/data" --exec-root="$W/exec" \
    --pidfile="$W/dockerd.pid" -H "unix://$W/docker.sock" \
    --iptables=false --ip6tables=false --bridge=none --ip-forward=false \
    >"$W/dockerd.log" 2>&1 &
  own_daemon=$!
  export DOCKER_HOST="unix://$W/docker.sock"
  for _ in $(seq 100); do $DOCKER info >/dev/null 2>&1 && break; kill -0 "$own_daemon" || break; sleep 0.1; done
  $DOCKER info >/dev/null 2>&1 || { cat "$W/dockerd.log" >&2; fail "the daemon did not start"; }
  echo "started a daemon (pid $own_daemon) in $W in $(( ($(now_ms) - t) / 1000 )).$(( ($(now_ms) - t) % 1000 / 100 )) s"
fi
export DOCKER_BUILDKIT=1

# --- the runtime base ---------------------------------------------------------
step "runtime base image"
if $DOCKER image inspect debian:bookworm-slim >/dev/null 2>&1; then
  RUNTIME_IMAGE=debian:bookworm-slim
  echo "using $RUNTIME_IMAGE"
elif $DOCKER image inspect local/debian:bookworm-slim >/dev/null 2>&1; then
  RUNTIME_IMAGE=local/debian:bookworm-slim
  echo "using $RUNTIME_IMAGE"
else
  # No registry needed: a minimal Debian from the mirror apt already uses.
  mirror=$(grep -rhoE 'https?://[^ ]+/debian/?( |$)' /etc/apt/sources.list /etc/apt/sources.list.d/ 2>/dev/null \
    | head -1 | tr -d ' ' || true)
  mirror=${mirror:-http://deb.debian.org/debian}
  t=$(now_ms)
  debootstrap --variant=minbase bookworm "$W/rootfs" "$mirror" >"$W/debootstrap.log" 2>&1 \
    || { tail -20 "$W/debootstrap.log" >&2; fail "debootstrap failed"; }
  tar -C "$W/rootfs" --exclude='./var/cache/apt/archives/*.deb' --exclude='./var/lib/apt/lists/*' -c . \
    | $DOCKER import -c 'CMD ["bash"]' - local/debian:bookworm-slim >/dev/null
  rm -rf "$W/rootfs"
  RUNTIME_IMAGE=local/debian:bookworm-slim
  echo "made $RUNTIME_IMAGE from $mirror in $(( ($(now_ms) - t) / 1000 )) s"
fi

# --- the images ---------------------------------------------------------------
build_args=(--network host -f docker/Dockerfile --build-arg RUNTIME_IMAGE="$RUNTIME_IMAGE")
if [ $from_source = 1 ]; then
  step "images, built from source (docker/Dockerfile's builder stage)"
  RUST_IMAGE=${RUST_IMAGE:-rust:1.95-bookworm}
  local_rust=local/rust:$(rustc --version | cut -d' ' -f2)-bookworm
  if ! $DOCKER image inspect "$RUST_IMAGE" >/dev/null 2>&1 && $DOCKER image inspect "$local_rust" >/dev/null 2>&1; then
    RUST_IMAGE=$local_rust
    echo "using $RUST_IMAGE"
  elif ! $DOCKER image inspect "$RUST_IMAGE" >/dev/null 2>&1 && ! $DOCKER pull -q "$RUST_IMAGE" >/dev/null 2>&1; then
    # The toolchain already on this machine, in a builder image.
    t=$(now_ms)
    toolchain=$(rustc --print sysroot)
    $DOCKER run --name "$PROJECT-rust" --network host -v "$toolchain:/toolchain:ro" "$RUNTIME_IMAGE" bash -c '
      set -e
      apt-get update -qq && apt-get install -y -qq --no-install-recommends gcc libc6-dev >/dev/null
      rm -rf /var/lib/apt/lists/*
      mkdir -p /usr/local/rust /usr/local/cargo && cp -a /toolchain/. /usr/local/rust/' >"$W/rust-image.log" 2>&1 \
      || { tail -20 "$W/rust-image.log" >&2; $DOCKER rm -f "$PROJECT-rust" >/dev/null; fail "making the builder image failed"; }
    RUST_IMAGE=$local_rust
    $DOCKER commit -c 'ENV PATH=/usr/local/rust/bin:/usr/local/cargo/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
      -c 'ENV CARGO_HOME=/usr/local/cargo' "$PROJECT-rust" "$RUST_IMAGE" >/dev/null
    $DOCKER rm "$PROJECT-rust" >/dev/null
    echo "made $RUST_IMAGE from $toolchain in $(( ($(now_ms) - t) / 1000 )) s"
  fi
  secret=()
  [ -s /etc/ssl/certs/ca-certificates.crt ] && secret=(--secret id=cacerts,src=/etc/ssl/certs/ca-certificates.crt)
  context=$ROOT
  build_args+=(--build-arg RUST_IMAGE="$RUST_IMAGE" "${secret[@]}")
else
  step "images, from the binaries built on this machine (target/debug)"
  [ -x target/debug/sim-server ] && [ -x target/debug/babbler ] || cargo build -p sim-server -p babbler
  mkdir -p "$W/context"
  strip -o "$W/context/sim-server" target/debug/sim-server
  strip -o "$W/context/babbler" target/debug/babbler
  context=$W/context
  build_args+=(--build-arg BINARIES=prebuilt)
fi
t=$(now_ms)
for target in sim-server babbler; do
  $DOCKER build -q "${build_args[@]}" --target $target -t binding-affordances/$target:$TAG "$context" >/dev/null \
    || fail "building $target failed"
done
echo "built both images in $(( ($(now_ms) - t) / 1000 )) s"
for target in sim-server babbler; do
  size=$($DOCKER image inspect -f '{{.Size}}' binding-affordances/$target:$TAG)
  echo "binding-affordances/$target:$TAG: $(( size / 1000 / 1000 )).$(( size / 100000 % 10 )) MB"
done
# Nothing but the binary, its libraries and the user's files: no shell.
if $DOCKER run --rm --entrypoint /bin/sh binding-affordances/sim-server:$TAG -c true >/dev/null 2>&1; then
  fail "the server image has a shell"
fi

SERVER=target/debug/sim-server
BABBLER=target/debug/babbler
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
wait_healthy() { # container, deadline in s: prints the seconds it took
  local start; start=$(now_ms)
  while :; do
    case "$($DOCKER inspect -f '{{.State.Health.Status}}' "$1")" in
      healthy) echo "$(( ($(now_ms) - start) / 1000 )).$(( ($(now_ms) - start) % 1000 / 100 ))"; return 0 ;;
      unhealthy) $DOCKER logs "$1" >&2; fail "$1 is unhealthy" ;;
    esac
    [ $(( $(now_ms) - start )) -lt $(( $2 * 1000 )) ] || { $DOCKER logs "$1" >&2; fail "$1 not healthy within $2 s"; }
    sleep 0.1
  done
}

# --- (a) a server container, and a client on the host -------------------------
step "(a) the server container: healthy, a wrong token refused, a Step served, both in its metrics"
$DOCKER network create "$PROJECT-net" >/dev/null
port=$(free_port)
metrics_port=$(free_port)
$DOCKER run -d --name "$PROJECT-server" --network "$PROJECT-net" -p "127.0.0.1:$port:50051" \
  -p "127.0.0.1:$metrics_port:9090" -e SIM_SERVER_TOKEN="$TOKEN" binding-affordances/sim-server:$TAG \
  --listen 0.0.0.0:50051 --metrics 0.0.0.0:9090 >/dev/null 2>"$W/run.err" \
  || { cat "$W/run.err" >&2; fail "docker run failed"; }
took=$(wait_healthy "$PROJECT-server" 5)
echo "healthy $took s after start (deadline 5 s)"
if $BABBLER run --server "http://127.0.0.1:$port" --token wrong-token --object stick close-gripper >"$W/wrong.out" 2>&1; then
  fail "a wrong token was served"
fi
grep -q Unauthenticated "$W/wrong.out" || { cat "$W/wrong.out" >&2; fail "a wrong token was refused without Unauthenticated"; }
echo "a wrong token: refused (Unauthenticated)"
$BABBLER run --server "http://127.0.0.1:$port" --token "$TOKEN" --object stick --json "touch-object(0) close-gripper" >"$W/run.json"
python3 - "$W/run.json" <<'EOF'
import json, sys
run = json.load(open(sys.argv[1]))
steps = [s["behavior"] for s in run["steps"]]
assert steps == ["touch-object(0)", "close-gripper"], steps
print("served a Step to the host:", ", ".join(f'{s["behavior"]} (bound {s["bound"]})' for s in run["steps"]))
EOF
python3 - "$metrics_port" <<'EOF'
import sys, urllib.request
body = urllib.request.urlopen(f"http://127.0.0.1:{sys.argv[1]}/metrics", timeout=5).read().decode()
value = lambda name: float(next(l.split()[-1] for l in body.splitlines() if l.startswith(name + " ")))
behaviors = value("sim_server_behaviors_total")
refused = value('sim_server_rpc_errors_total{method="",code="Unauthenticated"}')
assert behaviors >= 2 and refused >= 1, (behaviors, refused)
print(f"metrics: {behaviors:.0f} behaviors, {refused:.0f} refused token counted")
EOF

# --- (c) SIGTERM ----------------------------------------------------------------
step "(c) docker kill -s TERM: the server exits by itself"
t=$(now_ms)
$DOCKER kill -s TERM "$PROJECT-server" >/dev/null
code=$($DOCKER wait "$PROJECT-server")
took=$(( $(now_ms) - t ))
[ "$code" = 0 ] || fail "the server exited with $code after SIGTERM (137 would be the daemon's kill)"
[ "$took" -lt 11000 ] || fail "the server took $took ms to exit after SIGTERM (deadline 11 s)"
echo "exit code 0, $took ms after SIGTERM"
$DOCKER rm "$PROJECT-server" >/dev/null

# --- TLS ------------------------------------------------------------------------
step "TLS: a server with a mounted leaf certificate, a client that trusts its CA"
certs=$W/certs
mkdir -p "$certs"
openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj "/CN=binding-affordances test CA" \
  -keyout "$certs/ca.key" -out "$certs/ca.pem" >/dev/null 2>&1
openssl req -newkey rsa:2048 -nodes -subj "/CN=localhost" -keyout "$certs/server.key" -out "$certs/server.csr" >/dev/null 2>&1
printf 'subjectAltName=DNS:localhost,DNS:sim-tls,IP:127.0.0.1\nbasicConstraints=CA:FALSE\nextendedKeyUsage=serverAuth\n' >"$certs/ext.cnf"
openssl x509 -req -in "$certs/server.csr" -CA "$certs/ca.pem" -CAkey "$certs/ca.key" -CAcreateserial \
  -days 2 -extfile "$certs/ext.cnf" -out "$certs/server.pem" >/dev/null 2>&1
chmod 644 "$certs/server.key" "$certs/server.pem" "$certs/ca.pem"
rm "$certs/ca.key"
port=$(free_port)
$DOCKER run -d --name "$PROJECT-tls" --network "$PROJECT-net" -p "127.0.0.1:$port:50051" \
  -v "$certs:/certs:ro" -e SIM_SERVER_TOKEN="$TOKEN" \
  -e SIM_SERVER_HEALTH_URL=https://localhost:50051 -e SIM_SERVER_HEALTH_CA_CERT=/certs/ca.pem \
  binding-affordances/sim-server:$TAG --listen 0.0.0.0:50051 --tls-cert /certs/server.pem --tls-key /certs/server.key \
  >/dev/null 2>"$W/run.err" || { cat "$W/run.err" >&2; fail "docker run failed"; }
took=$(wait_healthy "$PROJECT-tls" 5)
echo "healthy over TLS $took s after start"
$BABBLER run --server "https://localhost:$port" --ca-cert "$certs/ca.pem" --token "$TOKEN" --object stick close-gripper >/dev/null
echo "a client trusting the CA: served"
if $BABBLER run --server "https://localhost:$port" --token "$TOKEN" --object stick close-gripper >/dev/null 2>&1; then
  fail "a client without the CA was served over TLS"
fi
echo "a client without it: refused"
$DOCKER rm -f "$PROJECT-tls" >/dev/null

# --- (b) compose against a native run -------------------------------------------
step "(b) docker-compose: three servers and a babbler, against a native run"
results=$W/results
mkdir -p "$results"
chown 10001:10001 "$results" 2>/dev/null || chmod 777 "$results"
export SIM_SERVER_TOKEN=$TOKEN TAG RESULTS_DIR=$results BABBLER_OBJECT=stick BABBLER_SIM_MINUTES=3 BABBLER_SEED=7
t=$(now_ms)
docker-compose -p "$PROJECT" -f docker/compose.yaml up --no-build --abort-on-container-exit --exit-code-from babbler \
  >"$W/compose.log" 2>&1 || { tail -40 "$W/compose.log" >&2; fail "the compose run failed"; }
echo "compose run: $(( ($(now_ms) - t) / 1000 )) s"
docker-compose -p "$PROJECT" -f docker/compose.yaml down -v >/dev/null 2>&1
native=()
for _ in 1 2 3; do
  p=$(free_port)
  $SERVER --listen "127.0.0.1:$p" --token "$TOKEN" >"$W/native-$p.log" 2>&1 &
  native_pids+=($!)
  native+=(--server "http://127.0.0.1:$p")
  for _ in $(seq 100); do $SERVER health --server "http://127.0.0.1:$p" >/dev/null 2>&1 && break; sleep 0.1; done
done
mkdir -p "$W/native"
$BABBLER "${native[@]}" --token "$TOKEN" learn --object stick --sim-minutes 3 --seed 7 --out "$W/native" >"$W/native.log" 2>&1 \
  || { tail -20 "$W/native.log" >&2; fail "the native run failed"; }
python3 - "$results/stick.json" "$W/native/stick.json" <<'EOF'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for key in ("entries", "candidates", "behaviors_run", "sim_seconds"):
    assert a[key] == b[key], f"{key} differs between the compose run and the native run"
print(f"the compose run's table equals the native run's: {len(a['entries'])} entries, "
      f"{len(a['candidates'])} candidates, {a['behaviors_run']} behaviors")
EOF

echo
echo "container test passed in $(( ($(now_ms) - script_start) / 1000 )) s"
