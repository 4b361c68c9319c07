#!/usr/bin/env bash
# Runs every fuzz target (or those named) for SECONDS each, seeded from the project's own test
# files. Needs cargo-fuzz (`cargo install cargo-fuzz`); RUSTC_BOOTSTRAP lets the stable toolchain
# take the sanitizer flags cargo-fuzz passes, so no nightly toolchain is needed.
#   fuzz/run.sh [SECONDS] [TARGET...]        e.g. fuzz/run.sh 600, fuzz/run.sh 60 map_image
set -euo pipefail
cd "$(dirname "$0")"
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(map_yaml map_image movingai_map movingai_scen launch_file scenario messages)
data=../tests/data

seed() { # seed TARGET FILE...: copies files (first 4 KiB) into the target's corpus
    local dir=corpus/$1
    shift
    mkdir -p "$dir"
    for f in "$@"; do head -c 4096 "$f" >"$dir/seed-$(basename "$f")"; done
}
seed map_yaml "$data"/ros-maps/*/*.yaml "$data"/paper/paper.yaml
seed map_image "$data"/ros-maps/nav2_map_server_testmap/testmap.{pgm,png,bmp} "$data"/paper/paper.pgm
seed movingai_map "$data"/movingai/dao/den201d.map
seed movingai_scen "$data"/movingai/dao/den201d.map.scen "$data"/movingai/room/8room_000.map.scen
seed launch_file ../launch/*.toml
mkdir -p corpus/scenario corpus/messages
printf '[[obstacles]]\nshape = "circle"\nradius = 0.3\nstart = [11.0, 7.0]\nwaypoints = [[6.0, 4.5]]\nspeed = 0.4\n' >corpus/scenario/seed-waypoints
printf '[[obstacles]]\nshape = "box"\nsize = [0.4, 0.6]\nstart = [3.0, 2.0]\nvelocity = [0.1, -0.2]\ndelay = 2.0\n' >corpus/scenario/seed-velocity

export RUSTC_BOOTSTRAP=1
for t in "${targets[@]}"; do
    echo "== $t: ${seconds} s"
    cargo fuzz run -O "$t" -- -max_total_time="$seconds" -rss_limit_mb=2048 -max_len=4096 2>&1 |
        grep -E '^(#[0-9]+ +DONE|Done|==[0-9]+==|SUMMARY|artifact_prefix|Test unit written|thread .* panicked)' || true
done
