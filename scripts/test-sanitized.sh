#!/bin/sh
# Builds the library, the commands and the tests (not the benchmarks) with
# AddressSanitizer, LeakSanitizer and UBSan in build-asan/ and runs the whole test
# suite there, then the concurrency tests under
# ThreadSanitizer in build-tsan/. Any report fails the run: UBSan halts at the first
# finding, LSan turns a leak into a non-zero exit, TSan exits with 66.
set -eu
cd "$(dirname "$0")/.."
jobs="${JOBS:-$(nproc)}"

# Third-party libraries (the Vulkan loader, the validation layer, lavapipe) that
# leak by themselves; tests/lsan.supp names only their frames, with the reason.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCYLCAST_SANITIZE=ON -DCYLCAST_TESTS=ON
cmake --build build-asan -j"$jobs"
# The "large" tests (the largest scene a file may hold) need several GB, and several
# times that under ASan; the plain build runs them.
ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE large

# ThreadSanitizer, on the tests that render on several threads at once (named
# *Concurrent*, in vulkan_test, session_test and split_test): only those binaries are built, to
# keep CI's two cores within its time. Any report fails the run (exitcode), and
# tests/tsan.supp may name only third-party libraries, each with its reason.
export TSAN_OPTIONS="suppressions=$PWD/tests/tsan.supp:halt_on_error=1:exitcode=66:second_deadlock_stack=1"
cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCYLCAST_SANITIZE_THREAD=ON -DCYLCAST_TESTS=ON
cmake --build build-tsan -j"$jobs" --target vulkan_test session_test split_test
ctest --test-dir build-tsan --output-on-failure -j"$jobs" -R Concurrent --no-tests=error
