// What the text importers (swc.h, csv.h) share: numbers read with std::from_chars,
// whatever the locale, and checked as the JSON loader checks them, and fields shown
// in messages. Internal to src/import/.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace cylcast::fields {

// The field as a message shows it after "got ": as written when it is printable ASCII
// without spaces, quotes or commas; else in double quotes, with \" \\ \t \r \n and
// \xHH escapes. Cut with "..." after 40 bytes.
std::string show(std::string_view field);

// Each returns nullptr when the field is fine and sets `out`; else the problem, as in
// "must be a number". A number is a decimal as std::from_chars reads it ("1", "-2.5",
// ".5", "1e-3"), with an optional leading '+'; nan and inf in any spelling are refused
// ("must be a finite number"), and so is anything after the number. A value too small
// for a double (1e-400) is zero; one too large, like any above 1e9, is out of range.

// A position: |x| <= 1e9 once rounded to a float, as the JSON loader checks it.
const char *coordinate(std::string_view field, float &out);
// A radius: >= 0 and <= 1e9, checked as a float. Zero (also a float zero, as 1e-50
// is) is left to the caller.
const char *radius(std::string_view field, float &out);
// A colour component, as a scene file's: in [0, 1e6]; above 1 is warned of where every
// cylinder has such a component (scene/warnings.h), as 0-255 values are likely meant.
const char *color_component(std::string_view field, float &out);
// A base-10 integer that fits 64 bits ("must be an integer").
const char *integer(std::string_view field, std::int64_t &out);

}  // namespace cylcast::fields
