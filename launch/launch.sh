#!/usr/bin/env bash
# Builds every process of the stack (release) and runs the launcher with the given arguments:
#   launch/launch.sh run launch/paper.toml
# The launcher finds map-server, global-planner, local-planner, sim-base, the viewer and
# ros2-bridge beside itself.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cargo build --release --quiet --workspace --bins --manifest-path "$root/Cargo.toml"
exec "$root/target/release/launch" "$@"
