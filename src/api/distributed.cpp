#include "cylcast/distributed.h"

#include <memory>

#include "api/guard.h"
#include "cylcast/scene.h"
#include "session/scene_data.h"
#include "split/share.h"

namespace cylcast::api {

namespace {

Scene split(const Scene &share, Exchange &exchange, bool consume) {
    return guarded([&] {
        auto data = std::make_shared<Scene::Data>();
        data->source = share.data().source;
        data->report = share.data().report;
        data->warnings = share.data().warnings;
        const LargeVector<CylinderDesc> &cylinders = share.data().scene.cylinders;
        auto *consumed = consume ? const_cast<LargeVector<CylinderDesc> *>(&cylinders) : nullptr;
        data->scene = split_by_space(share.data().scene, exchange, consumed);
        return Scene(std::move(data));
    });
}

}  // namespace

Scene split_scene(const Scene &share, Exchange &exchange) { return split(share, exchange, false); }

// The caller held the share's last copy: nothing else reads its cylinders.
Scene split_scene(Scene &&share, Exchange &exchange) {
    const Scene held = std::move(share);
    return split(held, exchange, held.data_use_count() == 1);
}

}  // namespace cylcast::api
