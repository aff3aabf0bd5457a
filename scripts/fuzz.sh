#!/bin/sh
# Fuzzes the scene loader, the HDF5 table's reader and the image readers for a bounded
# time, a third of it each: builds build-fuzz/ (clang 14, libFuzzer, ASan and UBSan;
# the loader and the readers alone, no Vulkan), then runs tests/fuzz/scene_fuzz on a
# copy of tests/fuzz/corpus, tests/fuzz/hdf5_fuzz on a copy of tests/fuzz/hdf5_corpus
# and tests/fuzz/image_fuzz on a copy of tests/fuzz/image_corpus, all kept in
# build-fuzz/, so the source tree is never written. Exits non-zero on any finding of
# any of them (a crash, a sanitizer report, a leak, a timeout, an allocation past the
# limit, an exception other than InputError); the input that caused it is in
# build-fuzz/findings/, named after its target.
#
# Usage: scripts/fuzz.sh [SECONDS]   (default 60; CYLCAST_FUZZ_JOBS sets the build's jobs)
set -eu

cd "$(dirname "$0")/.."
seconds=${1:-60}
build=build-fuzz

cmake -S . -B "$build" -DCYLCAST_FUZZ=ON -DCMAKE_CXX_COMPILER=/usr/bin/clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo </dev/null >/dev/null
cmake --build "$build" -j"${CYLCAST_FUZZ_JOBS:-$(nproc)}" </dev/null

# The corpora grow from run to run in build-fuzz/; old findings would only confuse.
mkdir -p "$build/corpus" "$build/hdf5_corpus" "$build/image_corpus"
cp tests/fuzz/corpus/* "$build/corpus/"
cp tests/fuzz/hdf5_corpus/* "$build/hdf5_corpus/"
cp tests/fuzz/image_corpus/* "$build/image_corpus/"
rm -rf "$build/findings"
mkdir "$build/findings"

# Each target gets a third of the time (the scene loader what is left over), and each
# runs whatever the one before found: a finding of any fails the run.
image_seconds=$((seconds / 3))
hdf5_seconds=$((seconds / 3))
scene_seconds=$((seconds - image_seconds - hdf5_seconds))
[ "$image_seconds" -ge 1 ] || image_seconds=1
[ "$hdf5_seconds" -ge 1 ] || hdf5_seconds=1
status=0

# -timeout: seconds per input; -rss_limit_mb also caps any single allocation;
# -max_len: a scene's structure shows in 64 KiB, and longer inputs only run slower.
"$build/scene_fuzz" "$build/corpus" -dict=tests/fuzz/scene.dict -max_total_time="$scene_seconds" \
  -timeout=10 -rss_limit_mb=1024 -max_len=65536 -artifact_prefix="$build/findings/scene-" \
  -print_final_stats=1 </dev/null || status=1

# -max_len 65536: the corpus' tables are 2 to 17 KiB, their metadata within the first few.
# libhdf5's own leaks on corrupt files are suppressed by tests/lsan.supp, which says why.
# libhdf5 asks malloc for sizes read from a corrupt file (2^56 bytes and more) and turns
# the null it gets into an error, as it does outside the sanitizers: so malloc may
# return null, and only a size past AddressSanitizer's 1 TiB is refused before it is
# tried; memory really touched is still held to -rss_limit_mb.
LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp:print_suppressions=0" ASAN_OPTIONS=allocator_may_return_null=1 \
  "$build/hdf5_fuzz" "$build/hdf5_corpus" -max_total_time="$hdf5_seconds" -timeout=10 -rss_limit_mb=2048 \
  -malloc_limit_mb=1048576 -max_len=65536 -artifact_prefix="$build/findings/hdf5-" -print_final_stats=1 </dev/null ||
  status=1

# -max_len 4096: a PNG's chunks and a PFM's header show in a few KiB, and DEFLATE
# lets 4 KiB of a valid PNG hold 4 MB of rows; decoded as floats, the largest image
# such a file can hold stays within -rss_limit_mb.
"$build/image_fuzz" "$build/image_corpus" -max_total_time="$image_seconds" \
  -timeout=10 -rss_limit_mb=2048 -max_len=4096 -artifact_prefix="$build/findings/image-" \
  -print_final_stats=1 </dev/null || status=1

exit "$status"
