#!/usr/bin/env bash
# Fuzzes Model::from_bytes, seeded with a small valid model. Needs a nightly toolchain and
# cargo-fuzz (`cargo install cargo-fuzz`). Usage: fuzz/run.sh [seconds, default 60]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
corpus=fuzz/corpus/model_from_bytes
if [ ! -f "$corpus/seed.gpb" ]; then
    mkdir -p "$corpus"
    tmp="$(mktemp -d)"
    cargo run --release -q -p gp-train -- --quiet synth --out "$tmp/db" --count 4 --resolution 4x4x8
    cargo run --release -q -p gp-train -- --quiet fit "$tmp/db" --out "$corpus/seed.gpb" --max-evals 50
    rm -rf "$tmp"
fi
cd fuzz
cargo +nightly fuzz run model_from_bytes "corpus/model_from_bytes" -- -max_total_time="$seconds" -max_len=65536
