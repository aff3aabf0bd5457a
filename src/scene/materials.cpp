#include "scene/materials.h"

#include <algorithm>
#include <string>

#include "util/error.h"
#include "util/text.h"

namespace cylcast {

std::uint32_t MaterialTable::entry(const CylinderDesc &c, std::size_t index) {
    if (c.specular < 0 || c.specular == weights_[0]) return 0;
    if (c.specular == last_weight_) return last_entry_;
    auto found = std::find(weights_.begin(), weights_.end(), c.specular);
    if (found == weights_.end()) {
        if (weights_.size() == kMaxSpecularValues) {
            throw InputError("cylinders[" + std::to_string(index) + "].specular: a scene may use at most " +
                             std::to_string(kMaxSpecularValues) + " specular weights, the material's included; " +
                             "this cylinder's " + shortest_text(c.specular) + " is one more");
        }
        found = weights_.insert(weights_.end(), c.specular);
    }
    last_weight_ = c.specular;
    last_entry_ = std::uint32_t(found - weights_.begin());
    return last_entry_;
}

void check_materials(const Scene &scene) {
    MaterialTable table(scene.material.specular);
    for (std::size_t i = 0; i < scene.cylinders.size(); ++i) table.entry(scene.cylinders[i], i);
}

}  // namespace cylcast
