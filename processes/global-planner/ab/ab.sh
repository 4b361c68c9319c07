#!/usr/bin/env bash
# A/B test of two versions of the A* engine (src/astar/) in one process: a shared host can
# slow whole runs by a third from minute to minute, so runs of two binaries one after the
# other cannot resolve a few percent. Here both versions take turns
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
src=processes/global-planner/src
version() { # REV NAME: that revision's A* engine as module NAME of the test crate
    local out="$crate/src/$2"
    rm -rf "$out" "$out.rs"
    if [ "$1" = work ]; then
        if [ -d "$repo/$src/astar" ]; then cp -r "$repo/$src/astar" "$out"
        else cp "$repo/$src/astar.rs" "$out.rs"; fi
    elif git -C "$repo" cat-file -e "$1:$src/astar/mod.rs" 2>/dev/null; then
        mkdir -p "$out"
        git -C "$repo" archive "$1" "$src/astar" | tar -x -C "$out" --strip-components=4
    else
        git -C "$repo" show "$1:$src/astar.rs" > "$out.rs"
    fi
    find "$crate/src" -path "$out*" -name '*.rs' -exec sed -i 's/crate::/global_planner::/g' {} +
}
version "$1" va
version "$2" vb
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
