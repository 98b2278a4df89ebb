#!/usr/bin/env bash
# Every check CI runs, step by step: formatting, lints, the Rust tests, then
# the Python package installed into .venv, its type stub and annotations
# checked, and its tests.
# Usage: bash scripts/check.sh
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "format (cargo fmt --check)"
cargo fmt --all -- --check

step "lints (cargo clippy --all-targets -D warnings)"
cargo clippy --workspace --all-targets -- -D warnings

step "docs (cargo doc --workspace --no-deps, warnings and broken intra-doc links refused)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps

step "tests (cargo test --workspace)"
cargo test --workspace

step "python wheel (pip wheel ./py-client: maturin, release)"
# Cargo's output folder (CARGO_TARGET_DIR when set).
target=${CARGO_TARGET_DIR:-target}
[ -x .venv/bin/python ] || python3 -m venv .venv
rm -rf "$target/wheels"
.venv/bin/python -m pip wheel --quiet --disable-pip-version-check --no-deps ./py-client -w "$target/wheels"

step "python environment (.venv: the wheel with its video extra, installed with no Rust toolchain on PATH; gymnasium, pytest, mypy)"
# A user without Rust installs the wheel: nothing on this PATH can compile.
wheel=$(ls "$target"/wheels/binding_affordances-*.whl)
env PATH=/usr/bin:/bin .venv/bin/python -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps "$wheel"
env PATH=/usr/bin:/bin .venv/bin/python -m pip install --quiet --disable-pip-version-check "${wheel}[video]" gymnasium pytest mypy

step "type stub against the built extension (mypy.stubtest binding_affordances._core)"
.venv/bin/python -m mypy.stubtest binding_affordances._core

step "type check of the package (mypy --strict)"
.venv/bin/python -m mypy --strict py-client/python/binding_affordances

step "python tests (pytest py-client/tests)"
# `cargo test` built this binary for sim-server's integration tests
# (building it again with `cargo build` would recompile part of the graph
# with other features).
server=$(cd "$target" && pwd)/debug/sim-server
[ -x "$server" ] || { echo "$server is missing" >&2; exit 1; }
BINDING_AFFORDANCES_SIM_SERVER="$server" .venv/bin/python -m pytest -q py-client/tests

step "all checks passed"
