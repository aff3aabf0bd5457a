#!/bin/sh
# Fuzzes the scene loader for a bounded time: builds build-fuzz/ (clang 14, libFuzzer,
# ASan and UBSan; the loader alone, no Vulkan), then runs tests/fuzz/scene_fuzz on a
# copy of tests/fuzz/corpus kept in build-fuzz/, so the source tree is never written.
# Exits non-zero on any finding (a crash, a sanitizer report, a leak, a timeout, an
# exception other than InputError); the input that caused it is in build-fuzz/findings/.
#
# Usage: scripts/fuzz.sh [SECONDS]   (default 60; CYLCAST_FUZZ_JOBS sets the build's jobs)
set -eu

cd "$(dirname "$0")/.."
seconds=${1:-60}
build=build-fuzz

cmake -S . -B "$build" -DCYLCAST_FUZZ=ON -DCMAKE_CXX_COMPILER=/usr/bin/clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo </dev/null >/dev/null
cmake --build "$build" -j"${CYLCAST_FUZZ_JOBS:-$(nproc)}" </dev/null

# The corpus grows from run to run in build-fuzz/; old findings would only confuse.
mkdir -p "$build/corpus"
cp tests/fuzz/corpus/* "$build/corpus/"
rm -rf "$build/findings"
mkdir "$build/findings"

# -timeout: seconds per input; -rss_limit_mb also caps any single allocation;
# -max_len: a scene's structure shows in 64 KiB, and longer inputs only run slower.
"$build/scene_fuzz" "$build/corpus" -dict=tests/fuzz/scene.dict -max_total_time="$seconds" \
  -timeout=10 -rss_limit_mb=1024 -max_len=65536 -artifact_prefix="$build/findings/" \
  -print_final_stats=1 </dev/null
