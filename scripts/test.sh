#!/usr/bin/env bash
# The whole test suite, from a fresh clone: formatting, lints, docs, the no_std core build, every
# Rust test, then the Python wheel (venv + maturin) and its pytest suite.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never

# each step prints the minutes and seconds since the start, so a slow CI run shows where
step() { printf '\n== [%dm%02ds] %s\n' $((SECONDS / 60)) $((SECONDS % 60)) "$*"; }

step "cargo fmt --check"
cargo fmt --all -- --check
step "cargo clippy -D warnings"
cargo clippy --workspace --all-targets -- -D warnings
step "rustdoc -D warnings"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps
step "no_std core build"
cargo build -p evdyn-core --no-default-features
step "release CLI (used by the Python tests)"
cargo build --release -p evdyn-cli
step "Rust tests"
# the report's browser test needs headless Chromium (Debian package chromium); it fails, not
# skips, without it here
if ! command -v chromium >/dev/null 2>&1; then
  apt-get update -qq && apt-get install -y -qq chromium >/dev/null
fi
export EVDYN_REQUIRE_BROWSER=1
# the Python extension and the benchmarks have no Rust tests (clippy checks them above; the
# Python suite below tests the extension), so they are not built a third time here
NO_TESTS=(--exclude evdyn-py --exclude evdyn-benches)
if command -v cargo-nextest >/dev/null 2>&1; then
  cargo nextest run --workspace "${NO_TESTS[@]}" --no-fail-fast
  cargo test --workspace "${NO_TESTS[@]}" --doc
else
  cargo test --workspace "${NO_TESTS[@]}"
fi

step "instruction counts (callgrind; ./scripts/instructions.sh --update re-baselines)"
./scripts/instructions.sh

step "Python wheel"
VENV=.venv
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null
"$VENV/bin/python" -m pip install -q "maturin>=1.5,<2" pytest numpy pandas mcap mcap-ros2-support "dask[distributed,dataframe]" matplotlib pyarrow
rm -rf target/wheels
"$VENV/bin/maturin" build --release -q -m crates/evdyn-py/Cargo.toml -o target/wheels
"$VENV/bin/python" -m pip install -q --force-reinstall --no-deps target/wheels/evdyn-*.whl
step "Python tests"
EVDYN_BIN="$PWD/target/release/evdyn" "$VENV/bin/python" -m pytest -q crates/evdyn-py/tests
step "all tests passed"
