#!/bin/sh
# Builds the seed corpora of the fuzz targets, fuzz/corpus/<target>/, from the
# repository's files and from body files written by the release binary:
#
#   mesh      tests/data/*.msh (every element kind and encoding), the malformed
#             meshes of tests/data/bad/; with --large also meshes/*.msh
#   body      the hex8 block tests/data/hex8_41a.msh reduced with each
#             configuration of tests/data/config/, a tet4 block with defaults,
#             and tests/data/*.ffrb (format 1: no digests, so the fuzzer
#             reaches the checks and the uses of the data; format 2: no
#             stiffening)
#   config    meshes/*.toml, src/config/example.toml, examples/pendulum/beam.toml,
#             tests/data/config/*.toml
#   scenario  examples/pendulum/pendulum.toml, tests/data/scenario/*.toml
#
# and the findings kept in tests/data/fuzz/<target>/. Existing corpus files
# stay (the fuzzer's own additions are kept across runs).
#
#   fuzz/seed.sh [--large]     (FFR_REDUCE_BIN overrides target/release/ffr-reduce)
set -eu
fuzz=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$fuzz")
bin=${FFR_REDUCE_BIN:-$root/target/release/ffr-reduce}
if [ ! -x "$bin" ]; then
    (cd "$root" && cargo build --release --bin ffr-reduce)
fi
corpus=$fuzz/corpus
mkdir -p "$corpus/mesh" "$corpus/body" "$corpus/config" "$corpus/scenario"

# copy DIR-PREFIX FILES...: copies each file as <prefix>-<name>.
copy() {
    dest=$1
    prefix=$2
    shift 2
    for f in "$@"; do
        [ -f "$f" ] && cp "$f" "$dest/$prefix-$(basename "$f")"
    done
    return 0
}

copy "$corpus/mesh" data "$root"/tests/data/*.msh
copy "$corpus/mesh" bad "$root"/tests/data/bad/*.msh
if [ "${1:-}" = --large ]; then
    copy "$corpus/mesh" shipped "$root"/meshes/*.msh
fi

copy "$corpus/config" meshes "$root"/meshes/*.toml
copy "$corpus/config" src "$root"/src/config/example.toml
copy "$corpus/config" pendulum "$root"/examples/pendulum/beam.toml
copy "$corpus/config" data "$root"/tests/data/config/*.toml

copy "$corpus/body" data "$root"/tests/data/*.ffrb

copy "$corpus/scenario" pendulum "$root"/examples/pendulum/pendulum.toml
copy "$corpus/scenario" data "$root"/tests/data/scenario/*.toml

for c in "$root"/tests/data/config/*.toml; do
    name=$(basename "$c" .toml)
    "$bin" "$root/tests/data/hex8_41a.msh" --config "$c" -q -o "$corpus/body/hex8-$name.ffrb" >/dev/null
done
"$bin" "$root/tests/data/hex8_41a.msh" --config "$root/tests/data/config/body.toml" \
    --method craig-bampton -n 2 -q -o "$corpus/body/hex8-craig-bampton.ffrb" >/dev/null
"$bin" "$root/tests/data/tet4_41a.msh" --no-config -n 2 -q -o "$corpus/body/tet4-free.ffrb" >/dev/null

for t in mesh body config scenario; do
    copy "$corpus/$t" found "$root/tests/data/fuzz/$t"/*
    echo "$t: $(ls "$corpus/$t" | wc -l) files, $(du -sk "$corpus/$t" | cut -f1) kB"
done
