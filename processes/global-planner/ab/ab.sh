#!/usr/bin/env bash
# A/B test of two versions of the A* engine (src/astar.rs) in one process: the host this was
# written on slowed whole runs by up to a third from minute to minute, so runs of two
# binaries one after the other could not resolve a few percent. Here both versions take turns
# on chunks of 8 problems; functions are aligned to 64 bytes so that where the linker puts
# each copy does not matter much (two identical copies: b/a 1.004-1.015). Repeat runs agree
# to 1-2 %, so read a difference below 2 % as none; swap REV_A and REV_B to check one.
#
# usage: ab.sh REV_A REV_B MAP PLANNER [ROUNDS]
#   REV_A, REV_B  git revisions of the repository, or "work" for the working tree
#   MAP           a MovingAI map under tests/data/movingai without ".map", e.g. dao/den602d
#   PLANNER       traditional | improved
#   ROUNDS        rounds over the scenario file (default 5); prints the median of b/a
# Example: processes/global-planner/ab/ab.sh HEAD work dao/den602d traditional
set -euo pipefail
[ $# -ge 4 ] || { sed -n '2,/^# Example/p' "$0"; exit 1; }
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../../.." && pwd)
crate=${AB_DIR:-${TMPDIR:-/tmp}/zeronav-ab}
mkdir -p "$crate/src"
version() { # REV DEST: that revision's astar.rs as a module of the test crate
    if [ "$1" = work ]; then cat "$repo/processes/global-planner/src/astar.rs"
    else git -C "$repo" show "$1:processes/global-planner/src/astar.rs"; fi |
        sed 's/crate::/global_planner::/g' > "$2"
}
version "$1" "$crate/src/va.rs"
version "$2" "$crate/src/vb.rs"
cp "$here/main.rs" "$crate/src/main.rs"
cat > "$crate/Cargo.toml" <<TOML
[package]
name = "abx"
version = "0.1.0"
edition = "2021"

[dependencies]
global-planner = { path = "$repo/processes/global-planner" }
map-server = { path = "$repo/processes/map-server" }

[profile.release]
debug = 1
TOML
(cd "$crate" && RUSTFLAGS="-C llvm-args=-align-all-functions=6" cargo build --release -q)
cd "$repo/tests/data/movingai"
"$crate/target/release/abx" "$3" "$4" "${5:-5}"
