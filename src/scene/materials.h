// The materials of a scene: the specular weights its cylinders use, each an entry of
// the table the kernel reads (layout.h: CYLINDER_MATERIAL_SHIFT), the material's
// weight first.
#pragma once

#include <cstdint>
#include <vector>

#include "scene/scene.h"

namespace cylcast {

class MaterialTable {
public:
    explicit MaterialTable(float scene_weight) : weights_{scene_weight} {}

    // Cylinder `index`'s entry: 0 for the material's weight, else its own weight's,
    // added in the order of first use. InputError, naming the cylinder, past
    // kMaxSpecularValues weights.
    std::uint32_t entry(const CylinderDesc &c, std::size_t index);
    const std::vector<float> &weights() const { return weights_; }

private:
    std::vector<float> weights_;
    float last_weight_ = -1;  // the last lookup, which a run of equal weights repeats
    std::uint32_t last_entry_ = 0;
};

// The table's limit checked for a whole scene, as its loader must.
void check_materials(const Scene &scene);

}  // namespace cylcast
