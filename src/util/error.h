// The kinds of failure are part of the public API (include/cylcast/error.h).
#pragma once

#include "cylcast/error.h"
