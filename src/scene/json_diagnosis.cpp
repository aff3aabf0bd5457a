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
// the id means nothing to the user, and the position reads better last. `words` is the
// detail alone, `position` "line 3, column 5" (empty if nlohmann gave none).
struct Description {
    std::string words;
    std::string position;
};

Description split(const exception &error) {
    const std::string what = printable(error.what());
    const std::size_t at = what.find(" at line ");
    const std::size_t colon = at == std::string::npos ? at : what.find(": ", at);
    if (colon == std::string::npos) return {abbreviate(what, 200), {}};
    return {abbreviate(what.substr(colon + 2), 200), what.substr(at + 4, colon - at - 4)};
}

std::string describe(const exception &error) {
    const Description description = split(error);
    return description.position.empty() ? description.words
                                        : description.words + " (" + description.position + ")";
}

// ---- The likely cause of a syntax error ---------------------------------------------
// nlohmann names the token it did not expect, not the slip that put it there. The
// commonest slips leave a plain mark in the text next to that token (a value right
// after a value, a comma right before a closing bracket, a '/' or a '\'' where a token
// starts), so the text around it is looked at: a cause is named only when the bytes
// show it, and otherwise nlohmann's words stand alone.

bool space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool letter(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
bool identifier(char c) { return letter(c) || (c >= '0' && c <= '9') || c == '_'; }

// The last byte before `i` that is not whitespace, or npos.
std::size_t back_over_space(std::string_view text, std::size_t i) {
    while (i > 0 && space(text[i - 1])) --i;
    return i == 0 ? std::string_view::npos : i - 1;
}

std::size_t over_space(std::string_view text, std::size_t i) {
    while (i < text.size() && space(text[i])) ++i;
    return i;
}

// Where the token that nlohmann did not expect starts, found from the offset just past
// it, and whether it starts a value. npos when the bytes there are not that token.
struct Unexpected {
    std::size_t start = std::string_view::npos;
    bool value = false;     // a string, number, literal, '[' or '{'
    char bracket = 0;       // ']' or '}'
};

Unexpected unexpected_token(std::string_view text, std::size_t end, const std::string &token,
                            const std::string &words) {
    Unexpected found;
    const std::size_t mark = words.find(" - unexpected ");
    if (mark == std::string::npos || end > text.size()) return found;
    const std::string_view what = std::string_view(words).substr(mark + 14);
    const auto at = [&](std::string_view spelled, bool value, char bracket) {
        if (end < spelled.size() || text.substr(end - spelled.size(), spelled.size()) != spelled) return;
        found = {end - spelled.size(), value, bracket};
    };
    // The lexer starts a string's or a number's token afresh, so `token` is all of it.
    if (what.starts_with("string literal") || what.starts_with("number literal")) at(token, true, 0);
    else if (what.starts_with("true literal")) at("true", true, 0);
    else if (what.starts_with("false literal")) at("false", true, 0);
    else if (what.starts_with("null literal")) at("null", true, 0);
    else if (what.starts_with("'['")) at("[", true, 0);
    else if (what.starts_with("'{'")) at("{", true, 0);
    else if (what.starts_with("']'")) at("]", false, ']');
    else if (what.starts_with("'}'")) at("}", false, '}');
    return found;
}

// The start of the file, shown for a file that is not JSON at all.
std::string opening(std::string_view text, std::size_t start) {
    std::string_view line = text.substr(start);
    line = line.substr(0, std::min(line.find_first_of("\r\n"), std::size_t(32)));
    return "'" + abbreviate(printable(std::string(line)), 40) + "'";
}

// "missing comma before line 6, column 3?" and the like, or "" when the text shows no
// cause. `end` is nlohmann's offset: just past the byte or token it stopped at.
std::string likely_cause(std::string_view text, std::size_t end, const std::string &token,
                         const std::string &words) {
    const auto starts = [&](std::string_view prefix) { return words.starts_with(prefix); };
    const Unexpected unexpected = unexpected_token(text, end, token, words);
    if (unexpected.start != std::string_view::npos) {
        const std::size_t before = back_over_space(text, unexpected.start);
        if (before == std::string_view::npos) return {};
        // After a value, an object or array wants ',' or its bracket, a key wants ':'.
        if (unexpected.value && (starts("syntax error while parsing object - ") ||
                                 starts("syntax error while parsing array - ")))
            return "missing comma before " + position_of(text, unexpected.start) + "?";
        if (unexpected.value && starts("syntax error while parsing object separator - "))
            return "missing colon before " + position_of(text, unexpected.start) + "?";
        if (unexpected.bracket != 0 && text[before] == ',')
            return "trailing comma at " + position_of(text, before) + ": JSON allows none before '" +
                   unexpected.bracket + "'";
        return {};
    }
    if (words.find(" - invalid literal;") == std::string::npos || end == 0 || end > text.size()) return {};
    // The byte the lexer stopped at, and whether a token starts there (not inside "tru/").
    const std::size_t bad = end - 1;
    const bool token_starts = bad == 0 || !letter(text[bad - 1]);
    if (token_starts && text[bad] == '/' && bad + 1 < text.size() && (text[bad + 1] == '/' || text[bad + 1] == '*'))
        return "comment at " + position_of(text, bad) + ": JSON has no comments";
    if (token_starts && text[bad] == '\'')
        return "single quote at " + position_of(text, bad) + ": JSON strings use double quotes";
    if (!identifier(text[bad])) return {};
    std::size_t word = bad;
    while (word > 0 && identifier(text[word - 1])) --word;
    std::size_t word_end = bad;
    while (word_end < text.size() && identifier(text[word_end])) ++word_end;
    const std::size_t before = back_over_space(text, word);
    // The first thing in the file, a byte order mark aside, is a word: not JSON at all.
    const std::size_t first = over_space(text, text.starts_with("\xEF\xBB\xBF") ? 3 : 0);
    if (word == first && letter(text[word]) && starts("syntax error while parsing value - "))
        return "the file does not look like JSON: it starts with " + opening(text, first);
    const std::size_t after = over_space(text, word_end);
    if (letter(text[word]) && starts("syntax error while parsing object key - ") && before != std::string_view::npos &&
        (text[before] == '{' || text[before] == ',') && after < text.size() && text[after] == ':')
        return "unquoted key at " + position_of(text, word) + ": JSON keys are strings in double quotes";
    return {};
}

// A SAX handler: nlohmann keeps just one of two equal keys, silently, so the handler
// checks every object's keys itself, and tracks where the parser is to name the offender.
class Checker {
public:
    Checker(std::string_view text, const std::string &source) : text_(text), source_(source) {}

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

    bool parse_error(std::size_t end, const std::string &token, const exception &error) {
        // 406 is "number overflow": a literal beyond a double, such as 1e400. It has no
        // position, but the handler knows the field.
        if (error.id == 406) {
            const std::string path = current_path();
            throw InputError(source_ + ": " + (path.empty() ? "top level" : path) +
                             " must be within float range, got " + abbreviate(token, kShownSize));
        }
        const Description description = split(error);
        const std::string cause = likely_cause(text_, end, token, description.words);
        if (!cause.empty()) throw InputError(source_ + ": invalid JSON: " + cause + " (" + description.words + ")");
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

    std::string_view text_;
    const std::string &source_;
    std::vector<Level> levels_;
};

// A SAX handler that writes what nlohmann's dump() would, but stops writing once the
// text is long enough to be cut, and only counts how deep the value nests: a hostile
// file can neither flood the message nor make anything recurse.
//
// A number is shown as the file writes it: nlohmann's value would show 1e-400 as 0.0,
// -0 as 0 and 1e1 as 10.0. The literals are found in the text in order, past strings,
// as the parser reaches them: in valid JSON they are the parser's numbers, one for one.
class Shower {
public:
    explicit Shower(std::string_view text) : text_in_(text) {}

    bool null() { return scalar("null"); }
    bool boolean(bool value) { return scalar(value ? "true" : "false"); }
    bool number_integer(json::number_integer_t) { return scalar(next_number()); }
    bool number_unsigned(json::number_unsigned_t) { return scalar(next_number()); }
    bool number_float(json::number_float_t, const std::string &) { return scalar(next_number()); }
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
    std::string next_number() {
        const auto number_byte = [](char c) {
            return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E';
        };
        std::size_t &i = cursor_;
        while (i < text_in_.size() && !(text_in_[i] == '-' || (text_in_[i] >= '0' && text_in_[i] <= '9'))) {
            if (text_in_[i] == '"')
                for (++i; i < text_in_.size() && text_in_[i] != '"'; ++i) i += text_in_[i] == '\\';
            ++i;
        }
        const std::size_t start = i;
        while (i < text_in_.size() && number_byte(text_in_[i])) ++i;
        return std::string(text_in_.substr(start, std::min(i - start, kShownSize + 1)));
    }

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

    std::string_view text_in_;
    std::size_t cursor_ = 0;  // in text_in_, past the numbers shown so far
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
    Checker checker(text, source);
    json::sax_parse(text.begin(), text.end(), &checker);
}

std::string show_json(std::string_view text) {
    Shower shower(text);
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
