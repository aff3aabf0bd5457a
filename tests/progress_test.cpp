// The command line's progress text (src/cli/progress.cpp, compiled into this test
// itself: it belongs to the executable, not to the library).
#include <gtest/gtest.h>

#include "cli/progress.h"

namespace {

using cylcast::duration_text;

// Each form at its edges: a value rounds before it is split into units, so that no
// unit ever reads 60.
TEST(DurationText, RoundsBeforeItSplits) {
    const std::pair<double, const char *> cases[] = {
        {0, "0 s"},
        {0.4, "0 s"},
        {12.5, "13 s"},
        {59.4, "59 s"},
        {59.6, "1 min 00 s"},
        {60, "1 min 00 s"},
        {61.2, "1 min 01 s"},
        {119.4, "1 min 59 s"},
        {119.6, "2 min 00 s"},
        {185, "3 min 05 s"},
        {3599.4, "59 min 59 s"},
        {3599.6, "1 h 00 min"},
        {3600, "1 h 00 min"},
        {3629, "1 h 00 min"},
        {3631, "1 h 01 min"},
        {7169, "1 h 59 min"},
        {7171, "2 h 00 min"},
        {7800, "2 h 10 min"},
        {86399.6, "24 h 00 min"},
    };
    for (const auto &[seconds, text] : cases) EXPECT_EQ(duration_text(seconds), text) << seconds;
}

// An estimate from a first second with almost nothing done can be enormous: it is
// split in doubles, never an integer that would overflow.
TEST(DurationText, HugeEstimatesAreWholeHours) {
    EXPECT_EQ(duration_text(3.6e9), "1000000 h 00 min");
    EXPECT_EQ(duration_text(3.6e13 + 90), "10000000000 h 02 min");
}

}  // namespace

namespace {

// The time left is the work left at the rate of the work so far: a quarter done in
// 10 s leaves 30 s, whatever share of the pixels that quarter was.
TEST(TimeLeft, IsTheWorkLeftAtTheRateOfTheWorkSoFar) {
    cylcast::api::Progress progress{.done = 900, .total = 1000};
    progress.work = 0.25;
    EXPECT_DOUBLE_EQ(cylcast::api::seconds_left(progress, 10), 30);
    progress.work = 1;
    EXPECT_DOUBLE_EQ(cylcast::api::seconds_left(progress, 10), 0);
    progress.work = 0;
    EXPECT_LT(cylcast::api::seconds_left(progress, 10), 0);  // nothing to tell by
}

}  // namespace
