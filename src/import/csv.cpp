#include "import/csv.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include "import/fields.h"
#include "scene/cylinder_rules.h"
#include "util/error.h"
#include "util/read_file.h"

// Debian's CSV libraries were weighed and not taken: libcsv (C, callbacks) keeps no
// line numbers, which every message here gives, and is lenient in ways RFC 4180 is
// not unless told; libfccp (fast-cpp-csv-parser, a 2016 snapshot) fixes the column
// count at compile time, reads numbers its own way and throws its own exceptions.
// What a table of cylinders needs is a page of code: fields split by commas, quotes
// with "" inside, CRLF, the line of every row.

namespace cylcast {
namespace {

constexpr std::size_t kMaxColumns = 1000;

enum Role : int { kIgnored = -1, kX0, kY0, kZ0, kX1, kY1, kZ1, kRadius, kRadius0, kRadius1, kR, kG, kB, kCaps, kRoles };
constexpr std::array<const char *, kRoles> kNames{"x0",     "y0",      "z0", "x1", "y1", "z1", "radius",
                                                  "radius0", "radius1", "r",  "g",  "b",  "caps"};

bool blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) {
    while (!s.empty() && blank(s.front())) s.remove_prefix(1);
    while (!s.empty() && blank(s.back())) s.remove_suffix(1);
    return s;
}

std::string lower(std::string_view s) {
    std::string out(s);
    for (char &c : out)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return out;
}

// The records of the text, one at a time, with the line each starts on. Lines that
// hold only spaces and tabs are skipped.
class Records {
public:
    Records(std::string_view text, const std::string &source) : text_(text), source_(source) {
        if (text_.starts_with("\xEF\xBB\xBF")) text_.remove_prefix(3);
    }

    // Stores at most `keep` fields in `fields` (which has room for them) and counts
    // them all in `count`. False when no record is left.
    bool next(std::size_t keep, std::vector<std::string> &fields, std::size_t &count, std::uint64_t &line) {
        skip_blank_lines();
        if (pos_ >= text_.size()) return false;
        line = line_;
        count = 0;
        for (;;) {
            std::string &field = count < keep ? fields[count] : extra_;
            ++count;
            read_field(field);
            if (pos_ < text_.size() && text_[pos_] == ',') {
                ++pos_;
                continue;
            }
            if (pos_ < text_.size()) ++pos_, ++line_;  // the newline
            return true;
        }
    }

private:
    void skip_blank_lines() {
        for (;;) {
            std::size_t i = pos_;
            while (i < text_.size() && (blank(text_[i]) || text_[i] == '\r')) ++i;
            if (i == text_.size()) {
                pos_ = i;
                return;
            }
            if (text_[i] != '\n') return;
            pos_ = i + 1;
            ++line_;
        }
    }

    // Leaves pos_ at the comma or newline after the field, or at the end.
    void read_field(std::string &field) {
        field.clear();
        while (pos_ < text_.size() && blank(text_[pos_])) ++pos_;
        if (pos_ < text_.size() && text_[pos_] == '"') {
            const std::uint64_t opened = line_;
            ++pos_;
            for (;;) {
                const std::size_t quote = text_.find('"', pos_);
                if (quote == std::string_view::npos)
                    throw InputError(source_ + ": line " + std::to_string(opened) +
                                     ": a quoted field opened here is not closed by the end of the file");
                const std::string_view part = text_.substr(pos_, quote - pos_);
                for (char c : part) line_ += c == '\n';
                field.append(part);
                pos_ = quote + 1;
                if (pos_ < text_.size() && text_[pos_] == '"') {
                    field.push_back('"');
                    ++pos_;
                    continue;
                }
                break;
            }
            while (pos_ < text_.size() && blank(text_[pos_])) ++pos_;
            if (pos_ + 1 < text_.size() && text_[pos_] == '\r' && text_[pos_ + 1] == '\n') ++pos_;
            if (pos_ == text_.size() - 1 && text_[pos_] == '\r') ++pos_;
            if (pos_ < text_.size() && text_[pos_] != ',' && text_[pos_] != '\n')
                throw InputError(source_ + ": line " + std::to_string(line_) +
                                 ": a quoted field must end at its closing quote, got " +
                                 fields::show(text_.substr(pos_, text_.find_first_of(",\r\n", pos_) - pos_)) +
                                 " after it");
            return;
        }
        const std::size_t start = pos_;
        while (pos_ < text_.size() && text_[pos_] != ',' && text_[pos_] != '\n') ++pos_;
        std::string_view value = text_.substr(start, pos_ - start);
        if ((pos_ == text_.size() || text_[pos_] == '\n') && value.ends_with('\r')) value.remove_suffix(1);
        field.assign(trim(value));
    }

    std::string_view text_;
    const std::string &source_;
    std::size_t pos_ = 0;
    std::uint64_t line_ = 1;
    std::string extra_;  // a field beyond `keep`, read and dropped
};

struct Header {
    std::vector<Role> roles;          // a column's role
    std::vector<std::string> names;   // as written, trimmed
    std::array<std::size_t, kRoles> column_of;  // a role's column, SIZE_MAX if none
    bool color = false;
    bool cone = false;  // radius0 and radius1, not radius

    std::string label(std::size_t column) const {
        return names[column].empty() ? "field " + std::to_string(column + 1) + " (unnamed)" : "column " + names[column];
    }
};

Header read_header(const std::vector<std::string> &fields, std::size_t count, std::uint64_t line,
                   const std::string &source) {
    const std::string where = source + ": header (line " + std::to_string(line) + "): ";
    if (count > kMaxColumns)
        throw InputError(where + "has more than " + std::to_string(kMaxColumns) + " columns, got " +
                         std::to_string(count));
    Header header;
    std::string unknown, semicolons;
    std::size_t unknowns = 0;
    std::array<std::size_t, kRoles> &column_of = header.column_of;
    column_of.fill(SIZE_MAX);
    for (std::size_t j = 0; j < count; ++j) {
        const std::string name(trim(fields[j]));
        header.names.push_back(name);
        Role role = kIgnored;
        const std::string key = lower(name);
        for (int k = 0; k < kRoles; ++k)
            if (key == kNames[k]) role = Role(k);
        if (role == kIgnored && !name.empty()) {
            unknown += (unknowns++ ? ", " : "") + fields::show(name);
            if (semicolons.empty() && name.find(';') != std::string::npos) semicolons = name;
        }
        header.roles.push_back(role);
    }
    // As spreadsheets write CSV where the decimal mark is a comma.
    if (!semicolons.empty())
        throw InputError(where + "columns are separated by commas, not semicolons (export the table with commas "
                                 "between fields and points in numbers), got " + fields::show(semicolons));
    if (unknowns)
        throw InputError(where + (unknowns == 1 ? "unknown column " : "unknown columns ") + unknown +
                         " (known: x0, y0, z0, x1, y1, z1, radius, radius0, radius1, r, g, b, caps; a column with an "
                         "empty name is ignored)");
    for (std::size_t j = 0; j < count; ++j) {
        const Role role = header.roles[j];
        if (role == kIgnored) continue;
        if (column_of[role] != SIZE_MAX)
            throw InputError(where + "column " + kNames[role] + " appears twice (fields " +
                             std::to_string(column_of[role] + 1) + " and " + std::to_string(j + 1) + ")");
        column_of[role] = j;
    }
    const int cone_radii = (column_of[kRadius0] != SIZE_MAX) + (column_of[kRadius1] != SIZE_MAX);
    if (cone_radii == 1)
        throw InputError(where + "columns radius0 and radius1 come together or not at all: " +
                         (column_of[kRadius0] == SIZE_MAX ? "radius0" : "radius1") + " missing");
    if (cone_radii == 2 && column_of[kRadius] != SIZE_MAX)
        throw InputError(where + "columns radius0 and radius1 replace column radius: give one or the other");
    header.cone = cone_radii == 2;
    std::string missing;
    for (int k = kX0; k <= kRadius; ++k)
        if (column_of[k] == SIZE_MAX && !(k == kRadius && header.cone))
            missing += (missing.empty() ? "" : ", ") + std::string(kNames[k]);
    if (!missing.empty()) throw InputError(where + "required column missing: " + missing);
    const int colors = (column_of[kR] != SIZE_MAX) + (column_of[kG] != SIZE_MAX) + (column_of[kB] != SIZE_MAX);
    if (colors != 0 && colors != 3) {
        std::string absent;
        for (int k = kR; k <= kB; ++k)
            if (column_of[k] == SIZE_MAX) absent += (absent.empty() ? "" : ", ") + std::string(kNames[k]);
        throw InputError(where + "columns r, g and b come together or not at all: " + absent + " missing");
    }
    header.color = colors == 3;
    return header;
}

// 1, true and flat close both ends with a flat cap; 0, false and none leave them
// open; round ends each with a ball. In any case.
bool read_caps(std::string_view field, Ends &out) {
    const std::string value = lower(field);
    if (value == "1" || value == "true" || value == "flat") return out = kCapped, true;
    if (value == "0" || value == "false" || value == "none") return out = kOpen, true;
    if (value == "round") return out = Ends{End::round, End::round}, true;
    return false;
}

// A cone's radii, each >= 0 (read already), as the scene file's "radii" are checked.
// Equal radii are a cylinder's one radius, as a scene file writes them back.
void read_cone(CylinderDesc &cylinder, float r0, float r1, const Header &header, const std::vector<std::string> &fields,
               const std::string &where) {
    cylinder.radius = r0;
    cylinder.top_radius = r1 == r0 ? -1 : r1;
    if (const char *problem = rules::radii(r0, r1, cylinder.sphere()))
        throw InputError(where + ", columns radius0, radius1: " + problem + ", got " +
                         fields::show(trim(fields[header.column_of[kRadius0]])) + ", " +
                         fields::show(trim(fields[header.column_of[kRadius1]])));
}

}  // namespace

Scene parse_csv(std::string_view text, const std::string &source, std::vector<std::string> *warnings) {
    Records records(text, source);
    std::vector<std::string> fields(kMaxColumns + 1);
    std::size_t count = 0;
    std::uint64_t line = 1;
    if (!records.next(fields.size(), fields, count, line))
        throw InputError(source + ": line 1: the header row is missing (the file is empty)");
    const Header header = read_header(fields, count, line, source);
    const std::size_t columns = header.roles.size();
    fields.resize(columns + 1);

    Scene scene;
    std::uint64_t row = 0;
    std::size_t n = 0;
    while (records.next(fields.size(), fields, n, line)) {
        ++row;
        const std::string where = source + ": row " + std::to_string(row) + " (line " + std::to_string(line) + ")";
        if (n < columns)
            throw InputError(where + ", " + header.label(n) + ": is missing (the row has " + std::to_string(n) +
                             " fields, the header " + std::to_string(columns) + ")");
        if (n > columns)
            throw InputError(where + ", field " + std::to_string(columns + 1) + ": is beyond the header's " +
                             std::to_string(columns) + " columns (the row has " + std::to_string(n) + "), got " +
                             fields::show(fields[columns]));
        if (scene.cylinders.size() == kMaxCylinders)
            throw InputError(where + ": is one more than the " + std::to_string(kMaxCylinders) +
                             " cylinders a scene may hold");
        CylinderDesc cylinder;
        float v[kRoles] = {};
        for (std::size_t j = 0; j < columns; ++j) {
            const Role role = header.roles[j];
            const std::string_view field = trim(fields[j]);
            const char *problem = nullptr;
            switch (role) {
            case kIgnored: break;
            case kRadius:
                // Unlike an SWC sample's, a row's radius of 0 is not skipped but refused, and a
                // negative one in the same words.
                problem = fields::radius(field, v[role]);
                if (!problem) problem = rules::positive(v[role]);
                else if (std::string_view(problem) == rules::non_negative(-1)) problem = rules::positive(-1);
                break;
            case kRadius0: case kRadius1: problem = fields::radius(field, v[role]); break;
            case kR: case kG: case kB: problem = fields::color_component(field, v[role]); break;
            case kCaps:
                if (!read_caps(field, cylinder.ends)) problem = "must be 0, 1, true, false, flat, round or none";
                break;
            default: problem = fields::coordinate(field, v[role]); break;
            }
            if (problem)
                throw InputError(where + ", " + header.label(j) + ": " + problem + ", got " + fields::show(field));
        }
        cylinder.base = {v[kX0], v[kY0], v[kZ0]};
        cylinder.top = {v[kX1], v[kY1], v[kZ1]};
        cylinder.radius = v[kRadius];
        if (header.color) cylinder.color = {v[kR], v[kG], v[kB]};
        if (rules::distinct_ends(cylinder.base, cylinder.top, cylinder.ends))
            throw InputError(where + ", columns x1, y1, z1: must differ from x0, y0, z0 (as floats) unless caps is "
                             "round, got " + fields::show(fields[header.column_of[kX1]]) + ", " +
                             fields::show(fields[header.column_of[kY1]]) + ", " +
                             fields::show(fields[header.column_of[kZ1]]));
        if (header.cone) read_cone(cylinder, v[kRadius0], v[kRadius1], header, fields, where);
        scene.cylinders.push_back(cylinder);
    }
    // Every data row is a cylinder or an error: no cylinder is no row.
    if (scene.cylinders.empty() && warnings != nullptr) warnings->push_back(source + ": a header and no rows to draw");
    return scene;
}

Scene load_csv(const std::filesystem::path &path, std::vector<std::string> *warnings) {
    const std::string text = read_whole_file(path, {std::size_t(1) << 32, "the 4 GiB a CSV file may be"});
    return parse_csv(text, path.string(), warnings);
}

}  // namespace cylcast
