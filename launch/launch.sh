#!/usr/bin/env bash
# Builds every binary and example of the workspace (release) and runs the launcher with the
# given arguments:
#   launch/launch.sh run launch/paper.toml
# The launcher finds map-server, global-planner, local-planner, sim-base, the viewer,
# ros2-bridge, the tunnel and the lab beside itself; launch files name the examples
# (examples/minimal-base.toml) by their place in target/release/examples.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cargo build --release --quiet --workspace --bins --examples --manifest-path "$root/Cargo.toml"
exec "$root/target/release/launch" "$@"
