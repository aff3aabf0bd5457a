// Ambient occlusion's rays: for each colour sample, occlusion_rays directions over the
// hemisphere around the surface normal, cosine-weighted, from a fixed low-discrepancy
// set (a Hammersley set, as for the pixel's samples: camera.h) that a hash of the pixel
// and the sample shifts (a Cranley-Patterson rotation). Nothing depends on a clock, a
// thread or the order of work, so every backend, band and thread count gives the same
// rays. Only + - * / and sqrt: bit for bit the same in both languages. Kernel header,
// single precision only: see bridge.h for the rules.

// A 32-bit mix of the pixel and the sample: two rounds of multiply and xor-shift, so
// that neighbouring pixels get unrelated rotations.
INLINE uint mix_bits(uint x) {
    x = x ^ (x >> 16u);
    x = x * 0x7feb352du;
    x = x ^ (x >> 15u);
    x = x * 0x846ca68bu;
    return x ^ (x >> 16u);
}

INLINE uint pixel_hash(uint px, uint py, uint sample_index) {
    return mix_bits(px ^ mix_bits(py ^ mix_bits(sample_index)));
}

// The top 24 bits as a fraction in [0, 1), exactly.
INLINE real unit_fraction(uint bits) {
    return real(bits >> 8u) * real(5.9604644775390625e-8);  // 2^-24
}

// (a + b) mod 1 for a, b in [0, 1).
INLINE real wrap_unit(real x) {
    return x >= real(1) ? x - real(1) : x;
}

// sin and cos of a turn's fraction v in [0, 1): the nearest quarter turn is taken out
// exactly, and the rest, within 45 degrees, goes to Taylor series accurate to 3e-9.
INLINE void sin_cos_turn(real v, OUT(real) s, OUT(real) c) {
    uint quarter = uint(v * real(4) + real(0.5));
    real a = (v - real(quarter) * real(0.25)) * real(6.283185307179586);
    real a2 = a * a;
    real sin_a = a * (real(1) - a2 * real(0.16666666666666666) *
                                    (real(1) - a2 * real(0.05) * (real(1) - a2 * real(0.023809523809523808) *
                                                                                  (real(1) - a2 * real(0.013888888888888888)))));
    real cos_a = real(1) - a2 * real(0.5) *
                               (real(1) - a2 * real(0.08333333333333333) *
                                              (real(1) - a2 * real(0.03333333333333333) *
                                                             (real(1) - a2 * real(0.017857142857142856))));
    uint q = quarter & 3u;
    s = q == 0u ? sin_a : q == 1u ? cos_a : q == 2u ? -sin_a : -cos_a;
    c = q == 0u ? cos_a : q == 1u ? -sin_a : q == 2u ? -cos_a : sin_a;
}

// Occlusion ray k of `count` for the sample: unit-ish (rounded) direction around the
// unit normal n. The tangents follow n without a branch on its direction but its
// sign (Duff et al. 2017, "Building an Orthonormal Basis, Revisited"); |sign + n.z| >= 1,
// so the division is safe.
INLINE vec3 occlusion_direction(vec3 n, uint k, uint count, uint hash) {
    real u = wrap_unit(real(k) / real(count) + real(0.5) / real(count) + unit_fraction(hash));
    real v = wrap_unit(real(bitfieldReverse(k)) * real(2.3283064365386963e-10) + unit_fraction(mix_bits(hash)));
    real s;
    real c;
    sin_cos_turn(v, s, c);
    real radius = sqrt(u);
    real up = sqrt(real(1) - u);
    real sign = n.z >= real(0) ? real(1) : real(-1);
    real a = real(-1) / (sign + n.z);
    real b = n.x * n.y * a;
    vec3 tangent = vec3(real(1) + sign * n.x * n.x * a, sign * b, -sign * n.x);
    vec3 bitangent = vec3(b, sign + n.y * n.y * a, -n.y);
    return tangent * (radius * c) + bitangent * (radius * s) + n * up;
}
