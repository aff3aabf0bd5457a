// Build-time tool: embeds a SPIR-V module in a C++ header, after decorating every
// floating-point arithmetic result NoContraction.
//
// The CPU backend matches lavapipe bit for bit only if the driver computes exactly
// the operations the kernel spells out. NoContraction (what GLSL's `precise` emits)
// forbids fusing them into multiply-adds, and Mesa then also keeps NIR's inexact
// algebraic rewrites (such as a*b + a*c -> a*(b + c)) away from them. Decorating
// every such instruction is `precise` on every line of the kernel, without writing it.
//
//   spirv_embed IN.spv OUT.h ARRAY_NAME
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

namespace {

constexpr uint32_t kMagic = 0x07230203;
constexpr uint32_t kOpExtInstImport = 11;
constexpr uint32_t kOpExtInst = 12;
constexpr uint32_t kOpDecorate = 71;
constexpr uint32_t kDecorationNoContraction = 42;

// Opcodes whose result is a floating-point arithmetic value (result id in word 2).
bool is_float_arithmetic(uint32_t opcode) {
    switch (opcode) {
        case 127:  // OpFNegate
        case 129:  // OpFAdd
        case 131:  // OpFSub
        case 133:  // OpFMul
        case 136:  // OpFDiv
        case 140:  // OpFRem
        case 141:  // OpFMod
        case 142:  // OpVectorTimesScalar
        case 143:  // OpMatrixTimesScalar
        case 144:  // OpVectorTimesMatrix
        case 145:  // OpMatrixTimesVector
        case 146:  // OpMatrixTimesMatrix
        case 147:  // OpOuterProduct
        case 148:  // OpDot
            return true;
        default:
            return false;
    }
}

// GLSL.std.450 instructions that drivers expand into multiplies and adds of their
// own choosing, beyond the reach of NoContraction: the kernel must spell them out
// (src/kernel/bridge.h), and the build fails if one slips in.
const char *expanded_ext_inst(uint32_t instruction) {
    switch (instruction) {
        case 46: return "FMix";
        case 49: return "SmoothStep";
        case 50: return "Fma";
        case 66: return "Length";
        case 67: return "Distance";
        case 68: return "Cross";
        case 69: return "Normalize";
        case 70: return "FaceForward";
        case 71: return "Reflect";
        case 72: return "Refract";
        default: return nullptr;
    }
}

// Annotation instructions: OpDecorate .. OpGroupMemberDecorate, OpDecorateId,
// OpDecorateString, OpMemberDecorateString. New decorations go after the last.
bool is_annotation(uint32_t opcode) {
    return (opcode >= 71 && opcode <= 75) || opcode == 332 || opcode == 5632 || opcode == 5633;
}

[[noreturn]] void fail(const std::string &message) {
    std::fprintf(stderr, "spirv_embed: %s\n", message.c_str());
    std::exit(1);
}

std::vector<uint32_t> read_words(const char *path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(std::string("cannot open ") + path);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
    if (bytes.size() % 4 != 0 || bytes.size() < 20) fail(std::string(path) + " is not a SPIR-V module");
    std::vector<uint32_t> words(bytes.size() / 4);
    std::copy(bytes.begin(), bytes.end(), reinterpret_cast<char *>(words.data()));
    if (words[0] != kMagic) fail(std::string(path) + " is not a little-endian SPIR-V module");
    return words;
}

std::vector<uint32_t> with_no_contraction(const std::vector<uint32_t> &words) {
    std::set<uint32_t> decorated, arithmetic;
    std::size_t insert_at = 0;
    uint32_t glsl_set = 0;
    for (std::size_t i = 5; i < words.size();) {
        uint32_t count = words[i] >> 16, opcode = words[i] & 0xffff;
        if (count == 0 || i + count > words.size()) fail("malformed instruction stream");
        if (opcode == kOpExtInstImport && count >= 3 &&
            std::string(reinterpret_cast<const char *>(&words[i + 2])).rfind("GLSL.std.450", 0) == 0) {
            glsl_set = words[i + 1];
        }
        if (opcode == kOpExtInst && count >= 5 && words[i + 3] == glsl_set) {
            if (const char *name = expanded_ext_inst(words[i + 4])) {
                fail(std::string("the shader uses GLSL.std.450 ") + name +
                     ", whose rounding the driver chooses: spell it out (src/kernel/bridge.h)");
            }
        }
        if (opcode == kOpDecorate && count >= 3 && words[i + 2] == kDecorationNoContraction) decorated.insert(words[i + 1]);
        if (is_annotation(opcode)) insert_at = i + count;
        if (is_float_arithmetic(opcode)) arithmetic.insert(words[i + 2]);
        i += count;
    }
    if (insert_at == 0) fail("no annotation section to extend");
    std::vector<uint32_t> added;
    for (uint32_t id : arithmetic) {
        if (decorated.count(id)) continue;
        added.insert(added.end(), {(3u << 16) | kOpDecorate, id, kDecorationNoContraction});
    }
    std::vector<uint32_t> out(words.begin(), words.begin() + std::ptrdiff_t(insert_at));
    out.insert(out.end(), added.begin(), added.end());
    out.insert(out.end(), words.begin() + std::ptrdiff_t(insert_at), words.end());
    return out;
}

void write_header(const char *path, const char *name, const std::vector<uint32_t> &words) {
    std::ofstream out(path);
    out << "// Generated by shaders/spirv_embed.cpp: do not edit.\n#pragma once\n#include <cstdint>\n\n"
        << "inline constexpr uint32_t " << name << "[] = {";
    for (std::size_t i = 0; i < words.size(); ++i) {
        out << (i % 8 == 0 ? "\n    " : " ") << words[i] << "u,";
    }
    out << "\n};\n";
    if (!out) fail(std::string("cannot write ") + path);
}

}  // namespace

int main(int argc, char **argv) {
    if (argc != 4) fail("usage: spirv_embed IN.spv OUT.h ARRAY_NAME");
    write_header(argv[2], argv[3], with_no_contraction(read_words(argv[1])));
    return 0;
}
