#include "scene/json_diagnosis.h"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <simdjson.h>
#include <vector>

#include "util/error.h"

namespace cylcast {
namespace {

using json = nlohmann::json;
using nlohmann::detail::exception;

// Cuts at a character boundary so a shortened message is still valid UTF-8.
std::string abbreviate(std::string text, std::size_t max_size) {
    if (text.size() <= max_size) return text;
    std::size_t cut = max_size - 3;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
    text.resize(cut);
    return text + "...";
}

constexpr std::size_t kShownSize = 80;
constexpr std::size_t kShownDepth = 8;

// nlohmann quotes the bytes it read last, so a file's bad UTF-8 would make the message
// bad UTF-8 too; then every byte past ASCII is written as \xHH.
std::string printable(const std::string &text) {
    if (simdjson::validate_utf8(text.data(), text.size())) return text;
    std::string result;
    for (const char c : text) {
        char escaped[8];
        std::snprintf(escaped, sizeof escaped, "\\x%02X", static_cast<unsigned char>(c));
        result += static_cast<unsigned char>(c) < 0x80 ? std::string(1, c) : std::string(escaped);
    }
    return result;
}

// nlohmann says "[json.exception.parse_error.101] parse error at line 3, column 5: <detail>";
// the id means nothing to the user, and the position reads better last.
std::string describe(const exception &error) {
    const std::string what = printable(error.what());
    const std::size_t at = what.find(" at line ");
    const std::size_t colon = at == std::string::npos ? at : what.find(": ", at);
    if (colon == std::string::npos) return abbreviate(what, 200);
    const std::string position = what.substr(at + 4, colon - at - 4);
    return abbreviate(what.substr(colon + 2), 200) + " (" + position + ")";
}

// A SAX handler: nlohmann keeps just one of two equal keys, silently, so the handler
// checks every object's keys itself, and tracks where the parser is to name the offender.
class Checker {
public:
    explicit Checker(const std::string &source) : source_(source) {}

    bool null() { return element(); }
    bool boolean(bool) { return element(); }
    bool number_integer(json::number_integer_t) { return element(); }
    bool number_unsigned(json::number_unsigned_t) { return element(); }
    bool number_float(json::number_float_t, const std::string &) { return element(); }
    bool string(std::string &) { return element(); }
    bool binary(json::binary_t &) { return element(); }
    bool start_object(std::size_t) { return open(false); }
    bool start_array(std::size_t) { return open(true); }
    bool end_object() { return close(); }
    bool end_array() { return close(); }

    bool key(std::string &key) {
        Level &top = levels_.back();
        top.key = key;
        if (!top.keys.insert(key).second) throw InputError(source_ + ": " + current_path() + " appears twice");
        return true;
    }

    bool parse_error(std::size_t, const std::string &token, const exception &error) {
        // 406 is "number overflow": a literal beyond a double, such as 1e400. It has no
        // position, but the handler knows the field.
        if (error.id == 406) {
            const std::string path = current_path();
            throw InputError(source_ + ": " + (path.empty() ? "top level" : path) +
                             " must be within float range, got " + abbreviate(token, kShownSize));
        }
        throw InputError(source_ + ": invalid JSON: " + describe(error));
    }

private:
    struct Level {
        explicit Level(bool array) : is_array(array) {}
        bool is_array;
        std::size_t elements = 0;  // finished so far: the index of the one being read
        std::string key;           // the latest, in an object
        std::set<std::string> keys;
    };

    // Built only on demand: building it at every level would cost time quadratic in
    // the nesting depth.
    std::string current_path() const {
        std::string path;
        for (const Level &level : levels_)
            path = level.is_array ? path + "[" + std::to_string(level.elements) + "]" : join_key(path, level.key);
        return path;
    }

    bool open(bool array) {
        levels_.emplace_back(array);
        return true;
    }
    bool close() {
        levels_.pop_back();
        return element();
    }
    bool element() {
        if (!levels_.empty()) ++levels_.back().elements;
        return true;
    }

    const std::string &source_;
    std::vector<Level> levels_;
};

// A SAX handler that writes what nlohmann's dump() would, but stops writing once the
// text is long enough to be cut, and only counts how deep the value nests: a hostile
// file can neither flood the message nor make anything recurse.
class Shower {
public:
    bool null() { return scalar("null"); }
    bool boolean(bool value) { return scalar(value ? "true" : "false"); }
    bool number_integer(json::number_integer_t value) { return scalar(std::to_string(value)); }
    bool number_unsigned(json::number_unsigned_t value) { return scalar(std::to_string(value)); }
    bool number_float(json::number_float_t value, const std::string &) { return scalar(json(value).dump()); }
    bool string(std::string &value) { return scalar(quoted(value)); }
    bool binary(json::binary_t &) { return true; }
    bool start_object(std::size_t) { return open('{'); }
    bool start_array(std::size_t) { return open('['); }
    bool end_object() { return close('}'); }
    bool end_array() { return close(']'); }
    bool parse_error(std::size_t, const std::string &, const exception &) { return false; }

    bool key(std::string &key) {
        start_element();
        write(quoted(key) + ":");
        after_key_ = true;
        return true;
    }

    std::string result() const {
        if (deepest_ > kShownDepth) return root_ == '[' ? "[...]" : "{...}";
        return abbreviate(text_, kShownSize);
    }

    static std::string quoted(const std::string &text) {
        return json(text).dump(-1, ' ', false, json::error_handler_t::replace);
    }

private:
    void write(const std::string &piece) {
        if (text_.size() <= kShownSize) text_ += piece;
    }
    void start_element() {
        if (after_key_) {
            after_key_ = false;
        } else if (!first_.empty()) {
            if (!first_.back()) write(",");
            first_.back() = false;
        }
    }
    bool scalar(const std::string &text) {
        start_element();
        write(text);
        return true;
    }
    bool open(char bracket) {
        start_element();
        if (first_.empty() && root_ == 0) root_ = bracket;
        write(std::string(1, bracket));
        first_.push_back(true);
        deepest_ = std::max(deepest_, first_.size());
        return true;
    }
    bool close(char bracket) {
        first_.pop_back();
        write(std::string(1, bracket));
        return true;
    }

    std::string text_;
    std::vector<bool> first_;  // per open array or object: nothing written in it yet
    bool after_key_ = false;
    char root_ = 0;
    std::size_t deepest_ = 0;
};

}  // namespace

void check_json(std::string_view text, const std::string &source) {
    // nlohmann takes a NUL byte for the end of input and would ignore what follows it.
    if (const std::size_t nul = text.find('\0'); nul != std::string_view::npos)
        throw InputError(source + ": invalid JSON: NUL byte (" + position_of(text, nul) + ")");
    Checker checker(source);
    json::sax_parse(text.begin(), text.end(), &checker);
}

std::string show_json(std::string_view text) {
    Shower shower;
    json::sax_parse(text.begin(), text.end(), &shower, json::input_format_t::json, false);
    return shower.result();
}

double read_number(std::string_view literal) { return json::parse(literal).get<double>(); }

// Keys from the file may hold anything, a newline included; quoting keeps the
// message on one line and unambiguous.
std::string join_key(const std::string &path, std::string_view key) {
    const bool plain = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    });
    const std::string name = plain ? std::string(key) : abbreviate(Shower::quoted(std::string(key)), kShownSize);
    return path.empty() ? name : path + "." + name;
}

std::string position_of(std::string_view text, std::size_t offset) {
    const std::string_view before = text.substr(0, offset);
    const std::size_t newline = before.rfind('\n');
    const std::size_t column = newline == std::string_view::npos ? offset + 1 : offset - newline;
    return "line " + std::to_string(std::count(before.begin(), before.end(), '\n') + 1) + ", column " +
           std::to_string(column);
}

}  // namespace cylcast
