#include "import/swc.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "import/fields.h"
#include "util/error.h"
#include "util/read_file.h"

// One pass over the lines reads and checks every field; sorts of (index, position)
// and (parent, position) pairs then find duplicates and each parent, and one walk up from every sample, each
// visited once, finds cycles and each sample's tree (its object): linear but for the
// sort, and never recursive.
// 10^6 samples (a 49 MB file) parse in about 0.3 s on one core (tests/import_test.cpp,
// SwcMillionSamplesLoadFast).

namespace cylcast {
namespace {

constexpr const char *kColumns[7] = {"index", "type", "x", "y", "z", "radius", "parent"};
constexpr std::uint32_t kNoParent = UINT32_MAX;

struct Sample {
    std::int64_t index;
    std::int64_t parent;  // negative: a root
    std::uint64_t line;   // 1-based
    std::int64_t type;
    glm::vec3 point;
    float radius;
};

[[noreturn]] void fail(const std::string &source, std::uint64_t line, const std::string &problem) {
    throw InputError(source + ": line " + std::to_string(line) + ": " + problem);
}

[[noreturn]] void fail_field(const std::string &source, std::uint64_t line, int column, const char *problem,
                             std::string_view value) {
    fail(source, line, std::string(kColumns[column]) + " " + problem + ", got " + fields::show(value));
}

bool blank(char c) { return c == ' ' || c == '\t'; }

// The fields of a line without its comment: up to 8, the 8th only to be reported.
int split(std::string_view line, std::string_view (&out)[8]) {
    int count = 0;
    std::size_t i = 0;
    while (count < 8) {
        while (i < line.size() && blank(line[i])) ++i;
        if (i == line.size()) break;
        const std::size_t start = i;
        while (i < line.size() && !blank(line[i])) ++i;
        out[count++] = line.substr(start, i - start);
    }
    return count;
}

Sample read_sample(const std::string &source, std::uint64_t number, std::string_view (&f)[8], int count) {
    if (count < 7)
        fail(source, number,
             std::string(kColumns[count]) + " is missing: a sample has 7 fields (index type x y z radius parent), got " +
                 std::to_string(count));
    if (count > 7) fail(source, number, "an 8th field follows parent (a sample has 7), got " + fields::show(f[7]));
    Sample s{};
    s.line = number;
    if (fields::integer(f[0], s.index) || s.index < 0)
        fail_field(source, number, 0, "must be a non-negative integer", f[0]);
    if (fields::integer(f[1], s.type) || s.type < 0)
        fail_field(source, number, 1, "must be a non-negative integer", f[1]);
    for (int axis = 0; axis < 3; ++axis)
        if (const char *problem = fields::coordinate(f[2 + axis], s.point[axis]))
            fail_field(source, number, 2 + axis, problem, f[2 + axis]);
    if (const char *problem = fields::radius(f[5], s.radius)) fail_field(source, number, 5, problem, f[5]);
    if (fields::integer(f[6], s.parent)) fail_field(source, number, 6, "must be an integer (-1 for a root)", f[6]);
    return s;
}

std::vector<Sample> read_samples(std::string_view text, const std::string &source) {
    std::vector<Sample> samples;
    if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
    std::uint64_t number = 0;
    std::size_t pos = 0;
    std::string_view f[8];
    while (pos < text.size()) {
        ++number;
        const void *newline = std::memchr(text.data() + pos, '\n', text.size() - pos);
        const std::size_t end = newline ? static_cast<const char *>(newline) - text.data() : text.size();
        std::string_view line = text.substr(pos, end - pos);
        pos = end + 1;
        if (line.ends_with('\r')) line.remove_suffix(1);
        if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
        // Seven fields between six commas or more, as a CSV export of a neuron writes
        // them; one comma is a decimal comma, which the field's own message shows.
        if (std::count(line.begin(), line.end(), ',') >= 6)
            fail(source, number, "fields are separated by spaces or tabs, not commas (index type x y z radius "
                                 "parent), got " + fields::show(line));
        const int count = split(line, f);
        if (count == 0) continue;
        if (samples.size() == kMaxSwcSamples)
            fail(source, number, "more than " + std::to_string(kMaxSwcSamples) + " samples, the most a file may hold");
        samples.push_back(read_sample(source, number, f, count));
    }
    return samples;
}

// For each sample, the position of its parent in `samples`, or kNoParent for a root.
std::vector<std::uint32_t> link(const std::vector<Sample> &samples, const std::string &source) {
    const std::size_t n = samples.size();
    std::vector<std::pair<std::int64_t, std::uint32_t>> keys(n);
    for (std::size_t i = 0; i < n; ++i) keys[i] = {samples[i].index, std::uint32_t(i)};
    std::sort(keys.begin(), keys.end());
    // The repeat that comes first in the file is the one reported, with its first use.
    std::size_t repeat = n, first = n;
    for (std::size_t k = 1, group = 0; k < n; ++k) {
        if (keys[k].first != keys[k - 1].first) {
            group = k;
            continue;
        }
        if (repeat == n || keys[k].second < repeat) repeat = keys[k].second, first = keys[group].second;
    }
    if (repeat != n)
        fail(source, samples[repeat].line,
             "index must differ from every other sample's (line " + std::to_string(samples[first].line) +
                 " has it too), got " + std::to_string(samples[repeat].index));
    // The parents, sorted too, are matched with the indices in one sequential walk: a
    // binary search for each would miss the caches about 20 times a sample.
    std::vector<std::pair<std::int64_t, std::uint32_t>> wanted;
    wanted.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
        if (samples[i].parent >= 0) wanted.push_back({samples[i].parent, std::uint32_t(i)});
    std::sort(wanted.begin(), wanted.end());
    std::vector<std::uint32_t> parent(n, kNoParent);
    std::size_t orphan = n;  // the first sample in the file whose parent is not there
    for (std::size_t w = 0, k = 0; w < wanted.size(); ++w) {
        while (k < n && keys[k].first < wanted[w].first) ++k;
        if (k < n && keys[k].first == wanted[w].first) {
            parent[wanted[w].second] = keys[k].second;
        } else {
            orphan = std::min<std::size_t>(orphan, wanted[w].second);
        }
    }
    if (orphan != n)
        fail(source, samples[orphan].line,
             "parent must be the index of a sample in the file (or -1 for a root), got " +
                 std::to_string(samples[orphan].parent));
    return parent;
}

// The cycle through j, named by its first line in the file, with a few of its lines.
[[noreturn]] void fail_cycle(const std::vector<Sample> &samples, const std::vector<std::uint32_t> &parent,
                             std::uint32_t j, const std::string &source) {
    std::vector<std::uint64_t> lines;
    std::uint32_t k = j;
    do {
        lines.push_back(samples[k].line);
        k = parent[k];
    } while (k != j);
    std::uint32_t earliest = j;
    for (k = parent[j]; k != j; k = parent[k])
        if (samples[k].line < samples[earliest].line) earliest = k;
    std::string listed;
    k = earliest;
    for (std::size_t shown = 0; shown < std::min<std::size_t>(lines.size(), 6); ++shown, k = parent[k])
        listed += (shown ? " -> " : "") + std::to_string(samples[k].line);
    listed += lines.size() > 6 ? " -> ..." : " -> " + std::to_string(samples[earliest].line);
    fail(source, samples[earliest].line,
         "parent closes a cycle of " + std::to_string(lines.size()) + " samples with no root (lines " + listed +
             "), got " + std::to_string(samples[earliest].parent));
}

// Each sample's tree, by the position of its root. Walks up from each sample in turn,
// marking what it passes, so that each sample is walked once: a walk that meets its
// own marks has found a cycle; one that ends at a root, or at a sample whose root is
// known, gives that root to every sample it passed.
std::vector<std::uint32_t> tree_roots(const std::vector<Sample> &samples, const std::vector<std::uint32_t> &parent,
                                      const std::string &source) {
    constexpr std::uint32_t kUnseen = UINT32_MAX, kOnWalk = UINT32_MAX - 1;  // positions are below 2^24
    std::vector<std::uint32_t> root(samples.size(), kUnseen);
    std::vector<std::uint32_t> walk;
    for (std::uint32_t i = 0; i < samples.size(); ++i) {
        walk.clear();
        std::uint32_t j = i;
        while (j != kNoParent && root[j] == kUnseen) {
            root[j] = kOnWalk;
            walk.push_back(j);
            j = parent[j];
        }
        if (j != kNoParent && root[j] == kOnWalk) fail_cycle(samples, parent, j, source);
        const std::uint32_t r = j == kNoParent ? walk.back() : root[j];
        for (std::uint32_t k : walk) root[k] = r;
    }
    return root;
}

// The somas drawn as balls: a soma root with no soma sample below it (one point), and
// NeuroMorpho's three points, a root and two soma samples below it, at the root's
// radius r either side of it along y (within r / 100), with no soma samples below them;
// those two are not drawn, the ball stands for them.
struct Somas {
    std::vector<bool> ball;    // the sample is a soma drawn as a ball of its radius
    std::vector<bool> hidden;  // a side point of a three-point soma: no cone to it
};

bool beside(const Sample &side, const Sample &centre, float along_y) {
    const float tolerance = centre.radius / 100;
    return std::abs(side.point.x - centre.point.x) <= tolerance && std::abs(side.point.z - centre.point.z) <= tolerance &&
           std::abs(side.point.y - (centre.point.y + along_y)) <= tolerance;
}

Somas find_somas(const std::vector<Sample> &samples, const std::vector<std::uint32_t> &parent) {
    const std::size_t n = samples.size();
    Somas somas{std::vector<bool>(n, false), std::vector<bool>(n, false)};
    std::vector<bool> soma_below(n, false);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> under_roots;  // (soma root, soma sample below it)
    for (std::uint32_t i = 0; i < n; ++i) {
        if (samples[i].type != 1 || parent[i] == kNoParent) continue;
        soma_below[parent[i]] = true;
        if (parent[parent[i]] == kNoParent && samples[parent[i]].type == 1) under_roots.emplace_back(parent[i], i);
    }
    for (std::uint32_t i = 0; i < n; ++i) somas.ball[i] = samples[i].type == 1 && parent[i] == kNoParent && !soma_below[i];
    std::sort(under_roots.begin(), under_roots.end());
    for (std::size_t k = 0; k < under_roots.size();) {
        std::size_t end = k;
        while (end < under_roots.size() && under_roots[end].first == under_roots[k].first) ++end;
        const Sample &centre = samples[under_roots[k].first];
        if (end - k == 2) {
            const std::uint32_t a = under_roots[k].second, b = under_roots[k + 1].second;
            const float r = centre.radius;
            const bool sides = (beside(samples[a], centre, -r) && beside(samples[b], centre, r)) ||
                               (beside(samples[a], centre, r) && beside(samples[b], centre, -r));
            if (sides && !soma_below[a] && !soma_below[b]) {
                somas.ball[under_roots[k].first] = true;
                somas.hidden[a] = somas.hidden[b] = true;
            }
        }
        k = end;
    }
    return somas;
}

}  // namespace

glm::vec3 swc_type_color(std::int64_t type) {
    switch (type) {
    case 1: return {0.90f, 0.60f, 0.05f};  // soma: amber
    case 2: return {0.05f, 0.25f, 0.90f};  // axon: blue
    case 3: return {0.85f, 0.08f, 0.05f};  // basal dendrite: red
    case 4: return {0.65f, 0.05f, 0.75f};  // apical dendrite: magenta
    default: return {0.45f, 0.45f, 0.45f};  // undefined, custom, unspecified neurite, glia: grey
    }
}

// Why a file of these samples draws nothing (issue 21: never a blank image without a word).
std::string nothing_drawn(const std::string &source, std::size_t samples) {
    if (samples == 0) return source + ": no samples to draw";
    return source + ": " + std::to_string(samples) + (samples == 1 ? " sample" : " samples") +
           " and nothing to draw between them (every link has zero length, or radius 0 at both ends)";
}

Scene parse_swc(std::string_view text, const std::string &source, std::vector<std::string> *warnings) {
    const std::vector<Sample> samples = read_samples(text, source);
    const std::vector<std::uint32_t> parent = link(samples, source);
    const std::vector<std::uint32_t> root = tree_roots(samples, parent, source);
    const Somas somas = find_somas(samples, parent);

    Scene scene;
    std::vector<std::uint32_t> object_of(samples.size(), kOwnObject);  // by the tree's root
    std::uint32_t objects = 0;
    const auto add = [&](std::uint32_t i, glm::vec3 base, float r0, glm::vec3 top, float r1) {
        if (r0 == 0 && r1 == 0) return;  // invisible, so skipped, as a zero-length link is
        if (scene.cylinders.size() == kMaxCylinders)  // cannot happen: one cylinder a sample at most
            fail(source, samples[i].line, "more than " + std::to_string(kMaxCylinders) + " cylinders");
        std::uint32_t &object = object_of[root[i]];
        if (object == kOwnObject) object = objects++;
        CylinderDesc c;
        c.base = base, c.top = top, c.radius = r0, c.color = swc_type_color(samples[i].type);
        if (r1 != r0) c.top_radius = r1;
        c.ends = {End::round, End::round};
        c.object = object;
        scene.cylinders.push_back(c);
    };
    for (std::uint32_t i = 0; i < samples.size(); ++i) {
        const Sample &s = samples[i];
        if (somas.ball[i]) {
            add(i, s.point, s.radius, s.point, s.radius);
        } else if (parent[i] != kNoParent && !somas.hidden[i] && s.point != samples[parent[i]].point) {
            const Sample &p = samples[parent[i]];
            // A neurite leaves the soma at its own radius: the soma's would make a trumpet.
            const float r0 = p.type == 1 && s.type != 1 ? s.radius : p.radius;
            add(i, p.point, r0, s.point, s.radius);
        }
    }
    if (scene.cylinders.empty() && warnings != nullptr) warnings->push_back(nothing_drawn(source, samples.size()));
    return scene;
}

Scene load_swc(const std::filesystem::path &path, std::vector<std::string> *warnings) {
    const std::string text = read_whole_file(path, {std::size_t(1) << 32, "the 4 GiB an SWC file may be"});
    return parse_swc(text, path.string(), warnings);
}

}  // namespace cylcast
