// What an api::Scene holds: the scene as the renderer reads it, and the name that
// its messages and warnings give it.
#pragma once

#include <string>

#include "cylcast/cylcast.h"
#include "scene/scene.h"

namespace cylcast::api {

struct Scene::Data {
    cylcast::Scene scene;
    std::string source;
};

}  // namespace cylcast::api
