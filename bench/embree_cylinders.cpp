// embree_cylinders: the Embree 3 peer of bench/peers.py. It renders a cylcast scene
// file the way cylcast does (same camera rays, same capped-cylinder solid, same
// Lambert + ambient shading and hard shadows), but on Embree's BVH, so that the
// benchmark can set cylcast's loop against a production ray-tracing kernel.
//
//   embree_cylinders SCENE.json COLOR.png [--id ID.png] [--threads N]
//
// It prints one line to stderr, in the format `cylcast render --stats` uses:
//   stats: load <ms> ms, build <ms> ms, render <ms> ms, write <ms> ms, rays <camera> <shadow>
// load is reading and parsing the JSON (simdjson's DOM), build is rtcCommitScene,
// render is the camera and shadow rays, write is encoding the PNGs (stb, level 8).
// The timed run of bench/peers.py writes the colour image alone, as cylcast does.
#include <embree3/rtcore.h>
#include <simdjson.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

namespace {

using Vec = std::array<float, 3>;

Vec operator+(Vec a, Vec b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec operator-(Vec a, Vec b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec operator*(Vec a, float s) { return {a[0] * s, a[1] * s, a[2] * s}; }
float dot(Vec a, Vec b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

struct Cylinder {
    Vec base;
    Vec axis;  // unit, base to top
    float height;
    float radius;
    Vec color;
};

struct Light {
    Vec to_light;  // unit, minus the file's direction
    Vec color;
};

// cylcast's pinhole camera reduced to the ray through a pixel's top-left corner and
// the steps to the next column and row (src/render/frame_setup.cpp camera_rays).
struct Camera {
    Vec eye;
    Vec corner;
    Vec step_x;
    Vec step_y;
};

struct Scene {
    int width = 640;
    int height = 480;
    Camera camera;
    Vec background{0, 0, 0};
    float ambient = 0.1f;
    bool shadows = true;
    std::vector<Light> lights;
    std::vector<Cylinder> cylinders;
};

double ms_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// ---- loading ---------------------------------------------------------------------

using Json = simdjson::dom::element;

std::array<double, 3> vec3d(Json e) {
    simdjson::dom::array a = e.get_array();
    if (a.size() != 3) throw std::runtime_error("a vec3 must have 3 numbers");
    return {double(a.at(0)), double(a.at(1)), double(a.at(2))};
}

Vec vec3f(Json e) {
    std::array<double, 3> d = vec3d(e);
    return {float(d[0]), float(d[1]), float(d[2])};
}

// The same arithmetic as cylcast: in double, rounded to float once at the end.
Camera make_camera(Json cam, int width, int height) {
    using D3 = std::array<double, 3>;
    auto sub = [](D3 a, D3 b) { return D3{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
    auto cross = [](D3 a, D3 b) {
        return D3{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    };
    auto unit = [](D3 a) {
        double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        return D3{a[0] / l, a[1] / l, a[2] / l};
    };
    auto to_f = [](D3 a) { return Vec{float(a[0]), float(a[1]), float(a[2])}; };
    D3 eye = vec3d(cam["eye"]);
    D3 up_hint{0, 1, 0};
    double fov = 45;
    if (Json e; cam["up"].get(e) == simdjson::SUCCESS) up_hint = vec3d(e);
    if (Json e; cam["fov"].get(e) == simdjson::SUCCESS) fov = double(e);
    D3 forward = unit(sub(vec3d(cam["target"]), eye));
    D3 right = unit(cross(forward, up_hint));
    D3 up = cross(right, forward);
    double hh = std::tan(fov * std::numbers::pi / 360.0);
    double hw = hh * width / height;
    Camera c;
    c.eye = to_f(eye);
    c.corner = to_f(D3{forward[0] - right[0] * hw + up[0] * hh, forward[1] - right[1] * hw + up[1] * hh,
                       forward[2] - right[2] * hw + up[2] * hh});
    double sx = 2 * hw / width, sy = 2 * hh / height;
    c.step_x = to_f(D3{right[0] * sx, right[1] * sx, right[2] * sx});
    c.step_y = to_f(D3{-up[0] * sy, -up[1] * sy, -up[2] * sy});
    return c;
}

Cylinder make_cylinder(Json e) {
    std::array<double, 3> b = vec3d(e["base"]), t = vec3d(e["top"]);
    if (bool caps; e["caps"].get(caps) == simdjson::SUCCESS && !caps) {
        throw std::runtime_error("open tubes (caps: false) are not supported: the benchmark uses capped cylinders");
    }
    // The axis and height from the float coordinates, in double, as cylcast does.
    std::array<double, 3> bf{float(b[0]), float(b[1]), float(b[2])}, tf{float(t[0]), float(t[1]), float(t[2])};
    double dx = tf[0] - bf[0], dy = tf[1] - bf[1], dz = tf[2] - bf[2];
    double h = std::sqrt(dx * dx + dy * dy + dz * dz);
    Cylinder c;
    c.base = {float(b[0]), float(b[1]), float(b[2])};
    c.axis = {float(dx / h), float(dy / h), float(dz / h)};
    c.height = float(h);
    c.radius = float(double(e["radius"]));
    c.color = {0.8f, 0.8f, 0.8f};
    if (Json col; e["color"].get(col) == simdjson::SUCCESS) c.color = vec3f(col);
    return c;
}

Light make_light(Json e) {
    std::array<double, 3> d = vec3d(e["direction"]);
    double l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    Light out;
    out.to_light = {float(-d[0] / l), float(-d[1] / l), float(-d[2] / l)};
    out.color = {1, 1, 1};
    if (Json c; e["color"].get(c) == simdjson::SUCCESS) out.color = vec3f(c);
    return out;
}

// The keys cylcast's loader validates are trusted here: the benchmark writes the file.
Scene load_scene(const char *path) {
    simdjson::dom::parser parser;
    Json doc = parser.load(path);
    Scene s;
    if (Json img; doc["image"].get(img) == simdjson::SUCCESS) {
        if (Json w; img["width"].get(w) == simdjson::SUCCESS) s.width = int(int64_t(w));
        if (Json h; img["height"].get(h) == simdjson::SUCCESS) s.height = int(int64_t(h));
    }
    s.camera = make_camera(doc["camera"], s.width, s.height);
    if (Json e; doc["background"].get(e) == simdjson::SUCCESS) s.background = vec3f(e);
    if (Json e; doc["ambient"].get(e) == simdjson::SUCCESS) s.ambient = float(double(e));
    if (Json e; doc["shadows"].get(e) == simdjson::SUCCESS) s.shadows = bool(e);
    if (Json e; doc["lights"].get(e) == simdjson::SUCCESS) {
        for (Json l : e.get_array()) s.lights.push_back(make_light(l));
    }
    simdjson::dom::array cyls = doc["cylinders"].get_array();
    s.cylinders.reserve(cyls.size());
    for (Json c : cyls) s.cylinders.push_back(make_cylinder(c));
    return s;
}

// ---- the cylinder, in Embree's callback style --------------------------------------

constexpr float kInf = std::numeric_limits<float>::infinity();

// The solid capped cylinder is the overlap of two intervals along the ray, as in
// cylcast: inside the infinite cylinder, and between the cap planes. The entry is the
// later start, the exit the earlier end; the bound that won names the part hit
// (0 side, 1 top, -1 bottom), which gives the normal. A ray starting inside hits at
// the exit, which is what the closed solid means.
struct Crossing {
    float t;
    int part;
};

bool lateral_interval(Vec xp, Vec dp, float r, float &lo, float &hi) {
    float a = dot(dp, dp);
    float c = dot(xp, xp) - r * r;
    if (a < 1e-30f) {  // parallel to the axis: inside for every t, or never
        lo = -kInf;
        hi = kInf;
        return c <= 0;
    }
    float k = dot(dp, xp);
    // k^2 - a c cancels for a thin cylinder far away (both terms ~ distance^2, their
    // difference ~ r^2), which moves silhouettes by a visible fraction of r. As in
    // cylcast: disc = a (r - l)(r + l), with l the ray's closest distance to the axis.
    Vec closest = xp + dp * (-k / a);
    float l = std::sqrt(dot(closest, closest));
    float disc = a * (r - l) * (r + l);
    if (disc < 0) return false;
    // The stable pair of roots: q never subtracts nearly equal numbers.
    float q = k >= 0 ? -(k + std::sqrt(disc)) : std::sqrt(disc) - k;
    if (q == 0) {
        lo = hi = -k / a;
        return true;
    }
    float t0 = q / a, t1 = c / q;
    lo = std::min(t0, t1);
    hi = std::max(t0, t1);
    return true;
}

bool slab_interval(float xn, float dn, float h, float &lo, float &hi, int &lo_part, int &hi_part) {
    if (std::fabs(dn) < 1e-30f) {  // perpendicular to the axis
        lo = -kInf;
        hi = kInf;
        lo_part = hi_part = 0;
        return xn >= 0 && xn <= h;
    }
    float t_bottom = -xn / dn, t_top = (h - xn) / dn;
    bool upward = dn > 0;
    lo = upward ? t_bottom : t_top;
    hi = upward ? t_top : t_bottom;
    lo_part = upward ? -1 : 1;
    hi_part = upward ? 1 : -1;
    return true;
}

bool intersect(const Cylinder &cyl, Vec org, Vec dir, float tnear, float tfar, Crossing &out) {
    Vec x = org - cyl.base;
    float xn = dot(x, cyl.axis), dn = dot(dir, cyl.axis);
    Vec xp = x - cyl.axis * xn, dp = dir - cyl.axis * dn;
    float lat_lo, lat_hi, slab_lo, slab_hi;
    int slab_lo_part, slab_hi_part;
    if (!lateral_interval(xp, dp, cyl.radius, lat_lo, lat_hi)) return false;
    if (!slab_interval(xn, dn, cyl.height, slab_lo, slab_hi, slab_lo_part, slab_hi_part)) return false;
    Crossing entry{lat_lo, 0}, exit{lat_hi, 0};
    if (slab_lo > lat_lo) entry = {slab_lo, slab_lo_part};
    if (slab_hi < lat_hi) exit = {slab_hi, slab_hi_part};
    if (entry.t > exit.t) return false;
    out = entry.t > tnear ? entry : exit;
    return out.t > tnear && out.t < tfar;
}

Vec outward_normal(const Cylinder &cyl, Vec org, Vec dir, const Crossing &c) {
    if (c.part != 0) return cyl.axis * float(c.part);
    Vec p = org + dir * c.t - cyl.base;
    Vec radial = p - cyl.axis * dot(p, cyl.axis);
    float len = std::sqrt(dot(radial, radial));
    return len > 0 ? radial * (1 / len) : cyl.axis;
}

// A tight box: along axis i the rim reaches r sqrt(1 - n_i^2) beyond either end.
void cylinder_bounds(const RTCBoundsFunctionArguments *args) {
    const Cylinder &c = static_cast<const Cylinder *>(args->geometryUserPtr)[args->primID];
    Vec top = c.base + c.axis * c.height;
    float lo[3], hi[3];
    for (int i = 0; i < 3; ++i) {
        float reach = c.radius * std::sqrt(std::max(0.0f, 1 - c.axis[i] * c.axis[i]));
        lo[i] = std::min(c.base[i], top[i]) - reach;
        hi[i] = std::max(c.base[i], top[i]) + reach;
    }
    *args->bounds_o = RTCBounds{lo[0], lo[1], lo[2], 0, hi[0], hi[1], hi[2], 0};
}

Vec ray_org(RTCRayN *r, unsigned n, unsigned i) {
    return {RTCRayN_org_x(r, n, i), RTCRayN_org_y(r, n, i), RTCRayN_org_z(r, n, i)};
}
Vec ray_dir(RTCRayN *r, unsigned n, unsigned i) {
    return {RTCRayN_dir_x(r, n, i), RTCRayN_dir_y(r, n, i), RTCRayN_dir_z(r, n, i)};
}

void cylinder_intersect(const RTCIntersectFunctionNArguments *args) {
    const Cylinder &cyl = static_cast<const Cylinder *>(args->geometryUserPtr)[args->primID];
    RTCRayN *ray = RTCRayHitN_RayN(args->rayhit, args->N);
    RTCHitN *hit = RTCRayHitN_HitN(args->rayhit, args->N);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        Vec o = ray_org(ray, args->N, i), d = ray_dir(ray, args->N, i);
        Crossing c;
        if (!intersect(cyl, o, d, RTCRayN_tnear(ray, args->N, i), RTCRayN_tfar(ray, args->N, i), c)) continue;
        Vec n = outward_normal(cyl, o, d, c);
        RTCRayN_tfar(ray, args->N, i) = c.t;
        RTCHitN_Ng_x(hit, args->N, i) = n[0];
        RTCHitN_Ng_y(hit, args->N, i) = n[1];
        RTCHitN_Ng_z(hit, args->N, i) = n[2];
        RTCHitN_u(hit, args->N, i) = 0;
        RTCHitN_v(hit, args->N, i) = 0;
        RTCHitN_primID(hit, args->N, i) = args->primID;
        RTCHitN_geomID(hit, args->N, i) = args->geomID;
        RTCHitN_instID(hit, args->N, i, 0) = args->context->instID[0];
    }
}

// A shadow ray carries the cylinder it leaves in its id. That cylinder is skipped, as
// cylcast skips it: a closed cylinder is convex, so light that leaves its lit side
// cannot meet it again, and the unlit side gets no shadow ray at all. No epsilon.
void cylinder_occluded(const RTCOccludedFunctionNArguments *args) {
    const Cylinder &cyl = static_cast<const Cylinder *>(args->geometryUserPtr)[args->primID];
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1 || RTCRayN_id(args->ray, args->N, i) == args->primID) continue;
        Crossing c;
        Vec o = ray_org(args->ray, args->N, i), d = ray_dir(args->ray, args->N, i);
        if (intersect(cyl, o, d, RTCRayN_tnear(args->ray, args->N, i), RTCRayN_tfar(args->ray, args->N, i), c)) {
            RTCRayN_tfar(args->ray, args->N, i) = -kInf;
        }
    }
}

RTCScene build_scene(RTCDevice device, const Scene &s) {
    RTCScene scene = rtcNewScene(device);
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(geom, unsigned(s.cylinders.size()));
    rtcSetGeometryUserData(geom, const_cast<Cylinder *>(s.cylinders.data()));
    rtcSetGeometryBoundsFunction(geom, cylinder_bounds, nullptr);
    rtcSetGeometryIntersectFunction(geom, cylinder_intersect);
    rtcSetGeometryOccludedFunction(geom, cylinder_occluded);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene);
    return scene;
}

// ---- rendering -----------------------------------------------------------------------

// A packet is a 4x2 block of pixels: neighbouring rays take the same BVH path.
constexpr int kPacketW = 4, kPacketH = 2, kTile = 16;

struct Frame {
    std::vector<float> color;     // linear RGB
    std::vector<uint32_t> ids;    // cylinder index + 1, 0 for the background
    std::atomic<uint64_t> camera_rays{0};
    std::atomic<uint64_t> shadow_rays{0};
};

struct Packet {
    RTCRayHit8 rh;
    alignas(32) int valid[8];  // Embree reads the mask as one vector
    int px[8], py[8];
};

void camera_packet(const Scene &s, int x0, int y0, Packet &p) {
    const Camera &c = s.camera;
    for (int i = 0; i < 8; ++i) {
        int x = x0 + i % kPacketW, y = y0 + i / kPacketW;
        p.px[i] = x;
        p.py[i] = y;
        p.valid[i] = x < s.width && y < s.height ? -1 : 0;
        // The centre ray, in cylcast's order of operations.
        Vec d = c.corner + c.step_x * float(x) + c.step_y * float(y) + (c.step_x * 0.5f + c.step_y * 0.5f);
        float len = std::sqrt(dot(d, d));
        d = {d[0] / len, d[1] / len, d[2] / len};
        p.rh.ray.org_x[i] = c.eye[0];
        p.rh.ray.org_y[i] = c.eye[1];
        p.rh.ray.org_z[i] = c.eye[2];
        p.rh.ray.dir_x[i] = d[0];
        p.rh.ray.dir_y[i] = d[1];
        p.rh.ray.dir_z[i] = d[2];
        p.rh.ray.tnear[i] = 0;
        p.rh.ray.tfar[i] = kInf;
        p.rh.ray.time[i] = 0;
        p.rh.ray.mask[i] = ~0u;
        p.rh.ray.id[i] = 0;
        p.rh.ray.flags[i] = 0;
        p.rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        p.rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
}

struct Lane {
    Vec point, normal, dir;
    bool hit;
};

Lane lane_of(const Packet &p, int i) {
    Lane l;
    l.hit = p.valid[i] == -1 && p.rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
    l.dir = {p.rh.ray.dir_x[i], p.rh.ray.dir_y[i], p.rh.ray.dir_z[i]};
    Vec o{p.rh.ray.org_x[i], p.rh.ray.org_y[i], p.rh.ray.org_z[i]};
    l.point = o + l.dir * p.rh.ray.tfar[i];
    l.normal = {p.rh.hit.Ng_x[i], p.rh.hit.Ng_y[i], p.rh.hit.Ng_z[i]};
    return l;
}

// Adds one light's contribution to `lit`, for the lanes it reaches, with one
// occlusion packet. The cosine uses the normal facing the viewer, as cylcast does.
void light_packet(RTCScene scene, const Scene &s, const Packet &p, const Light &light, Vec lit[8], Frame &f) {
    RTCRay8 shadow;
    alignas(32) int valid[8];
    float cosine[8];
    uint64_t count = 0;
    for (int i = 0; i < 8; ++i) {
        Lane l = lane_of(p, i);
        Vec facing = dot(l.normal, l.dir) > 0 ? l.normal * -1.0f : l.normal;
        cosine[i] = l.hit ? std::max(0.0f, dot(facing, light.to_light)) : 0.0f;
        // The unlit side of a closed cylinder is in its own shadow (cylcast's blocks_itself).
        bool self_blocked = s.shadows && dot(l.normal, light.to_light) <= 0;
        valid[i] = cosine[i] > 0 && !self_blocked ? -1 : 0;
        if (self_blocked) cosine[i] = 0;
        shadow.org_x[i] = l.point[0];
        shadow.org_y[i] = l.point[1];
        shadow.org_z[i] = l.point[2];
        shadow.dir_x[i] = light.to_light[0];
        shadow.dir_y[i] = light.to_light[1];
        shadow.dir_z[i] = light.to_light[2];
        shadow.tnear[i] = 0;
        shadow.tfar[i] = kInf;
        shadow.time[i] = 0;
        shadow.mask[i] = ~0u;
        shadow.id[i] = l.hit ? p.rh.hit.primID[i] : 0;
        shadow.flags[i] = 0;
        count += valid[i] == -1 && s.shadows;
    }
    if (s.shadows && count > 0) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        rtcOccluded8(valid, scene, &ctx, &shadow);
        f.shadow_rays += count;
    }
    for (int i = 0; i < 8; ++i) {
        bool blocked = s.shadows && valid[i] == -1 && shadow.tfar[i] == -kInf;
        if (valid[i] == -1 && !blocked) lit[i] = lit[i] + light.color * cosine[i];
    }
}

void shade_packet(RTCScene scene, const Scene &s, const Packet &p, Frame &f) {
    Vec lit[8] = {};
    for (const Light &light : s.lights) light_packet(scene, s, p, light, lit, f);
    for (int i = 0; i < 8; ++i) {
        if (p.valid[i] != -1) continue;
        size_t at = size_t(p.py[i]) * size_t(s.width) + size_t(p.px[i]);
        bool hit = p.rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
        f.ids[at] = hit ? p.rh.hit.primID[i] + 1 : 0;
        Vec c = s.background;
        if (hit) {
            const Cylinder &cyl = s.cylinders[p.rh.hit.primID[i]];
            for (int k = 0; k < 3; ++k) c[k] = cyl.color[k] * (s.ambient + lit[i][k]);
        }
        for (int k = 0; k < 3; ++k) f.color[at * 3 + k] = c[k];
    }
}

void render_tile(RTCScene scene, const Scene &s, int tx, int ty, Frame &f) {
    uint64_t rays = 0;
    for (int y = ty; y < std::min(ty + kTile, s.height); y += kPacketH) {
        for (int x = tx; x < std::min(tx + kTile, s.width); x += kPacketW) {
            alignas(32) Packet p;
            camera_packet(s, x, y, p);
            RTCIntersectContext ctx;
            rtcInitIntersectContext(&ctx);
            ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // camera rays of one block are coherent
            rtcIntersect8(p.valid, scene, &ctx, &p.rh);
            for (int i = 0; i < 8; ++i) rays += p.valid[i] == -1;
            shade_packet(scene, s, p, f);
        }
    }
    f.camera_rays += rays;
}

// Tiles are handed out by an atomic counter, so a thread that finishes early takes more.
void render(RTCScene scene, const Scene &s, unsigned threads, Frame &f) {
    size_t pixels = size_t(s.width) * size_t(s.height);
    f.color.assign(pixels * 3, 0.0f);
    f.ids.assign(pixels, 0);
    int tiles_x = (s.width + kTile - 1) / kTile, tiles_y = (s.height + kTile - 1) / kTile;
    std::atomic<int> next{0};
    auto work = [&] {
        for (int t; (t = next++) < tiles_x * tiles_y;) render_tile(scene, s, t % tiles_x * kTile, t / tiles_x * kTile, f);
    };
    std::vector<std::thread> pool;
    for (unsigned i = 0; i < threads; ++i) pool.emplace_back(work);
    for (std::thread &t : pool) t.join();
}

// ---- output --------------------------------------------------------------------------

uint8_t srgb_byte(float linear) {
    double c = std::clamp(double(linear), 0.0, 1.0);
    double e = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    return uint8_t(std::lround(e * 255.0));
}

void write_png(const std::string &path, int w, int h, const std::vector<uint8_t> &rgb) {
    if (!stbi_write_png(path.c_str(), w, h, 3, rgb.data(), w * 3)) throw std::runtime_error("cannot write " + path);
}

void write_images(const Scene &s, const Frame &f, const std::string &color_path, const std::string &id_path) {
    std::vector<uint8_t> rgb(f.color.size());
    for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = srgb_byte(f.color[i]);
    write_png(color_path, s.width, s.height, rgb);
    if (id_path.empty()) return;
    // cylcast's id encoding: k + 1 = r + 256 g + 65536 b.
    for (size_t i = 0; i < f.ids.size(); ++i) {
        for (int k = 0; k < 3; ++k) rgb[i * 3 + k] = uint8_t(f.ids[i] >> (8 * k));
    }
    write_png(id_path, s.width, s.height, rgb);
}

void report_embree_error(void *, RTCError code, const char *message) {
    std::fprintf(stderr, "embree_cylinders: embree error %d: %s\n", int(code), message);
}

int run(int argc, char **argv) {
    std::string id_path;
    unsigned threads = 2;
    for (int i = 3; i + 1 < argc; i += 2) {
        if (std::strcmp(argv[i], "--id") == 0) id_path = argv[i + 1];
        else if (std::strcmp(argv[i], "--threads") == 0) threads = unsigned(std::stoul(argv[i + 1]));
        else argc = 0;
    }
    if (argc < 3 || argc % 2 == 0) {
        std::fprintf(stderr, "usage: embree_cylinders SCENE.json COLOR.png [--id ID.png] [--threads N]\n");
        return 2;
    }
    auto start = std::chrono::steady_clock::now();
    Scene s = load_scene(argv[1]);
    double load_ms = ms_since(start);

    start = std::chrono::steady_clock::now();
    // The build's TBB pool gets the same number of threads as the render.
    std::string config = "threads=" + std::to_string(threads);
    RTCDevice device = rtcNewDevice(config.c_str());
    if (!device) throw std::runtime_error("rtcNewDevice failed");
    rtcSetDeviceErrorFunction(device, report_embree_error, nullptr);
    RTCScene scene = build_scene(device, s);
    double build_ms = ms_since(start);

    start = std::chrono::steady_clock::now();
    Frame f;
    render(scene, s, threads, f);
    double render_ms = ms_since(start);

    start = std::chrono::steady_clock::now();
    write_images(s, f, argv[2], id_path);
    double write_ms = ms_since(start);
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
    std::fprintf(stderr, "stats: load %.1f ms, build %.1f ms, render %.1f ms, write %.1f ms, rays %llu %llu\n",
                 load_ms, build_ms, render_ms, write_ms, (unsigned long long)f.camera_rays.load(),
                 (unsigned long long)f.shadow_rays.load());
    return 0;
}

}  // namespace

int main(int argc, char **argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "embree_cylinders: %s\n", e.what());
        return 3;
    }
}
