#include "import/fields.h"

#include <algorithm>
#include <charconv>
#include <initializer_list>
#include <cstdio>
#include <system_error>

#include "scene/cylinder_rules.h"

namespace cylcast::fields {
namespace {

constexpr std::size_t kShown = 40;

bool plain(unsigned char c) {
    return c > ' ' && c < 0x7F && c != '"' && c != '\\' && c != ',';
}

// Past a value from_chars finds out of range, whether it was too large (true) or too
// small (false) for a double: the decimal exponent of its first non-zero digit.
bool too_large(std::string_view number) {
    std::size_t i = number[0] == '-' ? 1 : 0;
    long long before_point = 0, leading_zeros = 0;
    bool point = false, nonzero = false;
    for (; i < number.size() && number[i] != 'e' && number[i] != 'E'; ++i) {
        if (number[i] == '.') {
            point = true;
            continue;
        }
        if (!point) ++before_point;
        if (!nonzero && number[i] == '0') {
            ++leading_zeros;
        } else {
            nonzero = true;
        }
    }
    long long exponent = 0;
    if (i < number.size()) {
        ++i;
        bool negative = false;
        if (i < number.size() && (number[i] == '-' || number[i] == '+')) negative = number[i++] == '-';
        for (; i < number.size(); ++i) exponent = std::min(exponent * 10 + (number[i] - '0'), 1LL << 40);
        if (negative) exponent = -exponent;
    }
    return before_point - leading_zeros - 1 + exponent > 0;
}

// A finite double, or the problem.
const char *number(std::string_view field, double &out) {
    if (field.size() > 1 && field[0] == '+' && field[1] != '-' && field[1] != '+') field.remove_prefix(1);
    const char *first = field.data(), *last = first + field.size();
    double x = 0;
    const auto [end, error] = std::from_chars(first, last, x, std::chars_format::general);
    if (field.empty() || end != last || error == std::errc::invalid_argument) return "must be a number";
    if (error == std::errc::result_out_of_range) {
        if (too_large(field)) return rules::kCoordinateRange;
        x = field[0] == '-' ? -0.0 : 0.0;
    } else if (const char *problem = rules::finite(x)) {
        return problem;
    }
    out = x;
    return nullptr;
}

// The number, rounded to a float once `checks` pass; else the first problem. Each rule
// takes any double, so the rounding comes after them and is always defined.
const char *read(std::string_view field, float &out, std::initializer_list<const char *(*)(double)> checks) {
    double x = 0;
    if (const char *problem = number(field, x)) return problem;
    for (auto check : checks)
        if (const char *problem = check(x)) return problem;
    out = static_cast<float>(x);
    return nullptr;
}

}  // namespace

std::string show(std::string_view field) {
    if (field.empty()) return "\"\"";
    const std::string_view cut = field.substr(0, kShown);
    bool all_plain = true;
    for (char c : cut) all_plain = all_plain && plain(static_cast<unsigned char>(c));
    std::string text;
    if (all_plain) {
        text = cut;
    } else {
        text = "\"";
        for (char c : cut) {
            const auto byte = static_cast<unsigned char>(c);
            switch (c) {
            case '"': text += "\\\""; break;
            case '\\': text += "\\\\"; break;
            case '\t': text += "\\t"; break;
            case '\r': text += "\\r"; break;
            case '\n': text += "\\n"; break;
            default:
                if (byte >= ' ' && byte < 0x7F) {
                    text += c;
                } else {
                    char hex[5];
                    std::snprintf(hex, sizeof hex, "\\x%02X", byte);
                    text += hex;
                }
            }
        }
        text += "\"";
    }
    if (field.size() > kShown) text += "...";
    return text;
}

const char *coordinate(std::string_view field, float &out) {
    return read(field, out, {rules::coordinate});
}

const char *radius(std::string_view field, float &out) {
    return read(field, out, {rules::non_negative, rules::radius_range});
}

const char *color_component(std::string_view field, float &out) {
    return read(field, out, {rules::color_component});
}

const char *integer(std::string_view field, std::int64_t &out) {
    if (field.size() > 1 && field[0] == '+' && field[1] != '-' && field[1] != '+') field.remove_prefix(1);
    const char *first = field.data(), *last = first + field.size();
    std::int64_t x = 0;
    const auto [end, error] = std::from_chars(first, last, x, 10);
    if (field.empty() || end != last || error != std::errc()) return "must be an integer";
    out = x;
    return nullptr;
}

}  // namespace cylcast::fields
