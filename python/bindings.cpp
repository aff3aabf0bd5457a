// _cylcast: the C++ API (include/cylcast/cylcast.h) for the package python/cylcast/,
// which checks and converts what Python hands over; numpy arrays of float32, float64
// and bool are read where they lie, whatever their strides.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "cylcast/cylcast.h"

namespace py = pybind11;
namespace api = cylcast::api;

namespace {

bool holds_ids(api::Aov aov) {
    return aov == api::Aov::id || aov == api::Aov::object;
}

api::ArrayView view_of(const py::array &a, const char *name) {
    api::Element element = api::Element::float32;
    if (a.dtype().is(py::dtype::of<double>())) {
        element = api::Element::float64;
    } else if (a.dtype().is(py::dtype::of<bool>())) {
        element = api::Element::boolean;
    } else if (a.dtype().is(py::dtype::of<std::int64_t>())) {
        element = api::Element::int64;
    } else if (!a.dtype().is(py::dtype::of<float>())) {
        throw py::value_error(std::string(name) + ": an array of float32, float64, int64 or bool is read, got " +
                              std::string(py::str(a.dtype())));
    }
    if (a.ndim() < 1 || a.ndim() > 2) throw py::value_error(std::string(name) + " must have 1 or 2 dimensions");
    const bool matrix = a.ndim() == 2;
    return api::ArrayView(a.data(), element, std::size_t(a.shape(0)), matrix ? std::size_t(a.shape(1)) : 1,
                          a.strides(0), matrix ? a.strides(1) : 0);
}

api::ArrayView optional_view(const std::optional<py::array> &a, const char *name) {
    return a ? view_of(*a, name) : api::ArrayView{};
}

using Arrays = std::vector<std::optional<py::array>>;

// python/cylcast/__init__.py hands over the cylinders' arrays as base, top, radius,
// color, caps, top_radius, ends, and the tubes' as points, offsets, radius, color;
// any may be None.
api::Scene from_arrays(const Arrays &cylinders, const Arrays &tubes, std::pair<int, int> tube_caps,
                       const std::string &settings, const std::string &source) {
    if (cylinders.size() != 7 || tubes.size() != 4) throw py::value_error("from_arrays: 7 and 4 arrays are read");
    const auto view = [](const Arrays &arrays, std::size_t k, const char *name) {
        return optional_view(arrays[k], name);
    };
    const api::CylinderArrays arrays{view(cylinders, 0, "base"),  view(cylinders, 1, "top"),
                                     view(cylinders, 2, "radius"), view(cylinders, 3, "color"),
                                     view(cylinders, 4, "caps"),   view(cylinders, 5, "top_radius"),
                                     view(cylinders, 6, "ends")};
    const api::TubeArrays tube_arrays{view(tubes, 0, "tubes.points"), view(tubes, 1, "tubes.offsets"),
                                      view(tubes, 2, "tubes.radius"), view(tubes, 3, "tubes.color"),
                                      api::End(tube_caps.first), api::End(tube_caps.second)};
    const py::gil_scoped_release release;  // the caller holds the arrays
    return api::Scene::from_arrays(arrays, tube_arrays, settings, source);
}

bool is_cancelled(const std::exception_ptr &error) {
    try {
        if (error) std::rethrow_exception(error);
    } catch (const api::Cancelled &) {
        return true;
    } catch (...) {
    }
    return false;
}

// What the signal handler raised; a KeyboardInterrupt says so when it stopped the render.
[[noreturn]] void raise_interrupt(const std::exception_ptr &error) {
    py::error_already_set raised;  // taken from Python, and dropped if replaced
    if (raised.matches(PyExc_KeyboardInterrupt) && is_cancelled(error)) throw api::Cancelled("the render was stopped");
    throw raised;
}

// Runs `work` on a thread of its own while this one, holding the GIL now and then,
// lets Python handle its signals: a KeyboardInterrupt (Ctrl-C) sets `cancel`, which
// stops the render, and is raised here once it has stopped.
template <class Work>
auto interruptible(std::atomic<bool> &cancel, Work work) {
    std::optional<decltype(work())> result;
    std::exception_ptr error;
    std::mutex lock;
    std::condition_variable finished;
    bool done = false;
    bool interrupted = false;
    {
        const py::gil_scoped_release release;
        std::thread worker([&] {
            try {
                result.emplace(work());
            } catch (...) {
                error = std::current_exception();
            }
            const std::lock_guard<std::mutex> hold(lock);
            done = true;
            finished.notify_one();
        });
        std::unique_lock<std::mutex> hold(lock);
        while (!finished.wait_for(hold, std::chrono::milliseconds(50), [&] { return done; })) {
            if (interrupted) continue;
            hold.unlock();
            {
                const py::gil_scoped_acquire gil;
                interrupted = PyErr_CheckSignals() != 0;  // the handler's exception is now set
            }
            cancel = cancel || interrupted;
            hold.lock();
        }
        hold.unlock();
        worker.join();
    }
    if (interrupted) raise_interrupt(error);
    if (error) std::rethrow_exception(error);
    return std::move(*result);
}

// The vector handed to numpy, which frees it with the array.
template <class T>
py::array owning(std::vector<T> &&values, std::vector<py::ssize_t> shape) {
    auto *held = new std::vector<T>(std::move(values));
    const py::capsule owner(held, [](void *p) { delete static_cast<std::vector<T> *>(p); });
    return py::array_t<T>(shape, held->data(), owner);
}

py::array as_array(api::Image &&image) {
    const py::ssize_t h = image.height, w = image.width;
    if (holds_ids(image.aov)) return owning(std::move(image.ids), {h, w});
    if (image.channels == 1) return owning(std::move(image.values), {h, w});
    return owning(std::move(image.values), {h, w, py::ssize_t(image.channels)});
}

api::Backend backend_of(const std::string &name) {
    if (name == "cpu") return api::Backend::cpu;
    if (name == "vulkan") return api::Backend::vulkan;
    if (name == "auto") return api::Backend::automatic;
    throw py::value_error("backend must be \"auto\", \"vulkan\" or \"cpu\", got \"" + name + "\"");
}

// What the session warned of, kept to hand to Python's warnings module once the GIL
// is held again: (0 scene, 1 backend; api::Warning::Kind), text.
using Warnings = std::vector<std::pair<int, std::string>>;

api::RenderOptions options_of(const std::string &backend, unsigned threads, bool validate,
                              std::optional<unsigned> device, Warnings &warnings) {
    api::RenderOptions options;
    options.backend = backend_of(backend);
    options.threads = threads;
    options.validate = validate;
    options.device = device;
    options.warning = [&warnings](const api::Warning &w) { warnings.emplace_back(int(w.kind), w.text); };
    return options;
}

api::View view_of(std::optional<std::array<double, 2>> orbit, bool orthographic) {
    return {.orbit = orbit, .orthographic = orthographic};
}

// outline: its width and linear colour, or None.
using OutlineArg = std::optional<std::pair<double, std::array<float, 3>>>;

std::pair<py::array, Warnings> render(const api::Scene &scene, const std::string &aov, const std::string &backend,
                                      unsigned threads, bool validate, std::optional<unsigned> device,
                                      std::optional<std::array<double, 2>> orbit, bool orthographic,
                                      const OutlineArg &outline) {
    Warnings warnings;
    api::RenderOptions options = options_of(backend, threads, validate, device, warnings);
    api::RenderRequest request{.aov = api::aov_from_name(aov), .view = view_of(orbit, orthographic)};
    if (outline) request.outline = api::Outline{outline->first, outline->second};
    std::atomic<bool> cancel{false};
    options.cancel = &cancel;
    api::Image image = interruptible(cancel, [&] {
        api::Session session(options);
        api::Image out;
        session.render(scene, request, [&](unsigned, api::Image &&frame) { out = std::move(frame); });
        session.close();
        return out;
    });
    return {as_array(std::move(image)), std::move(warnings)};
}

std::pair<py::dict, Warnings> check(const api::Scene &scene, const std::string &tolerance, unsigned threads,
                                    bool validate, std::optional<unsigned> device,
                                    std::optional<std::array<double, 2>> orbit, bool orthographic) {
    Warnings warnings;
    api::RenderOptions options = options_of("vulkan", threads, validate, device, warnings);
    api::Tolerance tol = api::Tolerance::automatic;
    if (tolerance == "exact") tol = api::Tolerance::exact;
    else if (tolerance == "gpu") tol = api::Tolerance::gpu;
    else if (tolerance != "auto")
        throw py::value_error("tolerance must be \"auto\", \"exact\" or \"gpu\", got \"" + tolerance + "\"");
    std::atomic<bool> cancel{false};
    options.cancel = &cancel;
    const api::CheckResult result = interruptible(cancel, [&] {
        api::Session session(options);
        api::CheckResult out = session.check(scene, tol, view_of(orbit, orthographic));
        session.close();
        return out;
    });
    py::dict aovs;
    for (const api::AovComparison &c : result.aovs) {
        aovs[api::name_of(c.aov)] = py::dict(py::arg("compared") = c.compared, py::arg("identical") = c.identical,
                                             py::arg("different") = c.different,
                                             py::arg("max_difference") = c.max_difference,
                                             py::arg("off_silhouette") = c.off_silhouette, py::arg("pass") = c.pass);
    }
    py::dict out(py::arg("pass") = result.pass, py::arg("tolerance") = result.exact ? "exact" : "gpu",
                 py::arg("cpu") = result.cpu, py::arg("vulkan") = result.vulkan, py::arg("aovs") = aovs);
    return {out, std::move(warnings)};
}

// An image from numpy, as render() returns them: H x W (depth, id) or H x W x 3.
void save(const py::array &image, const std::string &aov, const std::string &path, bool preview) {
    api::Image out;
    out.aov = api::aov_from_name(aov);
    out.height = unsigned(image.shape(0));
    out.width = unsigned(image.shape(1));
    out.channels = image.ndim() == 3 ? unsigned(image.shape(2)) : holds_ids(out.aov) ? 0 : 1;
    const std::size_t count = std::size_t(image.size());
    // python/cylcast/__init__.py hands over C-order uint32 ids or float32 values.
    if (holds_ids(out.aov)) {
        const auto ids = image.cast<py::array_t<std::uint32_t, py::array::c_style>>();
        out.ids.assign(ids.data(), ids.data() + count);
    } else {
        const auto values = image.cast<py::array_t<float, py::array::c_style>>();
        out.values.assign(values.data(), values.data() + count);
    }
    const py::gil_scoped_release release;
    api::save(out, path, preview);
}

void translate_errors(std::exception_ptr error) {
    try {
        if (error) std::rethrow_exception(error);
    } catch (const api::InputError &e) {
        PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const api::Cancelled &e) {
        PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    } catch (const api::RenderError &e) {
        PyErr_SetString(PyExc_RuntimeError, e.what());
    }
}

// --style's names (docs/molecules.md).
api::MoleculeStyle molecule_style(const std::string &name) {
    if (name == "licorice") return api::MoleculeStyle::licorice;
    if (name == "sticks") return api::MoleculeStyle::sticks;
    if (name == "ball-and-stick") return api::MoleculeStyle::ball_and_stick;
    throw py::value_error("style must be \"licorice\", \"sticks\" or \"ball-and-stick\", got \"" + name + "\"");
}

}  // namespace

// The docstrings are python/cylcast/__init__.py's, whose functions call these.
PYBIND11_MODULE(_cylcast, m) {
    py::register_exception_translator(translate_errors);
    m.def("version", &api::version);
    py::class_<api::StreamlineOptions>(m, "StreamlineOptions")
        .def(py::init<>())
        .def_readwrite("radius", &api::StreamlineOptions::radius)
        .def_readwrite("every", &api::StreamlineOptions::every)
        .def_readwrite("max_streamlines", &api::StreamlineOptions::max_streamlines)
        .def_readwrite("color", &api::StreamlineOptions::color);
    py::class_<api::Scene>(m, "Scene")
        .def_static("from_arrays", &from_arrays)
        .def_static("load", [](const std::string &path, const std::optional<std::string> &style,
                               const api::StreamlineOptions &tracts) {
            api::LoadOptions options;
            if (style) options.molecule.style = molecule_style(*style);
            options.streamlines = tracts;
            const py::gil_scoped_release release;
            return api::Scene::load(path, options);
        })
        .def_property_readonly("cylinder_count", &api::Scene::cylinder_count)
        .def_property_readonly("width", &api::Scene::width)
        .def_property_readonly("height", &api::Scene::height)
        .def_property_readonly("warnings", &api::Scene::warnings);
    m.def("render", &render);
    m.def("check", &check);
    m.def("save", &save);
}
