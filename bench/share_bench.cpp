// cylcast_share_bench FILE INDEX COUNT: loads share INDEX of COUNT of FILE's cylinders
// (LoadOptions::share; 0 1 is the whole file) through the public API, as a rank of a
// split render does, and prints the cylinders kept, the seconds the load took and the
// process's peak resident memory (getrusage), for bench/share_memory.py.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "cylcast/cylcast.h"

int main(int argc, char **argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: cylcast_share_bench FILE INDEX COUNT\n");
        return 2;
    }
    cylcast::api::LoadOptions options;
    options.share = {unsigned(std::strtoul(argv[2], nullptr, 10)), unsigned(std::strtoul(argv[3], nullptr, 10))};
    try {
        const auto start = std::chrono::steady_clock::now();
        const cylcast::api::Scene scene = cylcast::api::Scene::load(argv[1], options);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        rusage usage{};
        getrusage(RUSAGE_SELF, &usage);
        std::printf("cylinders %zu seconds %.3f peak_mb %.1f\n", scene.cylinder_count(), seconds,
                    double(usage.ru_maxrss) / 1024);
    } catch (const std::exception &error) {
        std::fprintf(stderr, "cylcast_share_bench: %s\n", error.what());
        return 1;
    }
}
