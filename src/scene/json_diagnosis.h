// The loader's error path. simdjson reads scene files fast but says little about what
// is wrong with one; when it objects, or a value breaks a rule, nlohmann-json reads
// the text again to explain: the position of a syntax error in nlohmann's words, the
// path of a duplicate key, the value as compact JSON.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace cylcast {

// Throws InputError("<source>: invalid JSON: ... (line L, column C)") for the first
// syntax error, NUL byte or duplicate key of `text`, or for a number beyond a double
// ("<source>: <path> must be within float range, got 1e400"). Returns if there is none.
// It keeps no document: memory grows with the nesting depth, not the file.
void check_json(std::string_view text, const std::string &source);

// The JSON value that starts at the front of `text` (and may be followed by anything)
// as compact JSON, cut to about 80 characters; "[...]" or "{...}" if it nests deeper
// than 8 levels. `text` must hold a whole valid value: check_json it first.
std::string show_json(std::string_view text);

// The value nlohmann gives a number literal that simdjson refuses: simdjson gives up on
// an exponent of many digits, even in 1e0000000000000000000001 (10) or
// 0e99999999999999999999 (0), which are valid JSON and were read before.
// `literal` must be a valid number, possibly followed by whitespace: check_json first.
double read_number(std::string_view literal);

// "camera" + "fov" -> "camera.fov"; a key that is not a plain identifier is quoted.
std::string join_key(const std::string &path, std::string_view key);

// nlohmann's way: line counted from 1, column the offset past the last newline.
std::string position_of(std::string_view text, std::size_t offset);

}  // namespace cylcast
