// What an api::Scene holds: the scene as the renderer reads it, the name that its
// messages and warnings give it, and how its file was read (for the memory estimate).
#pragma once

#include <string>
#include <vector>

#include "cylcast/scene.h"
#include "scene/scene.h"
#include "scene/scene_file.h"

namespace cylcast::api {

struct Scene::Data {
    cylcast::Scene scene;
    std::string source;
    LoadReport report;  // of a scene file read from disk; zeros otherwise
    std::vector<std::string> warnings;  // its reader's, about what the file held (import.h)

    // The reader's warnings, then `more` (the scene's likely mistakes).
    std::vector<std::string> warnings_with(std::vector<std::string> more) const {
        more.insert(more.begin(), warnings.begin(), warnings.end());
        return more;
    }
};

}  // namespace cylcast::api
