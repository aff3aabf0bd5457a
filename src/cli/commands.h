// The command line: render, check, diff, devices. Exit codes: 0 success; 1 the
// images differ beyond tolerance; 2 bad input or usage; 3 rendering failed.
#pragma once

namespace cylcast {

inline constexpr int kExitOk = 0;
inline constexpr int kExitDiffers = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitFailed = 3;


int run_cli(int argc, char **argv);

}  // namespace cylcast
