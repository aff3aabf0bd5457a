// What an api::Scene holds: the scene as the renderer reads it, the name that its
// messages and warnings give it, and how its file was read (for the memory estimate).
#pragma once

#include <string>

#include "cylcast/scene.h"
#include "scene/scene.h"
#include "scene/scene_file.h"

namespace cylcast::api {

struct Scene::Data {
    cylcast::Scene scene;
    std::string source;
    LoadReport report;  // of a scene file read from disk; zeros otherwise
};

}  // namespace cylcast::api
