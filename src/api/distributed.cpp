#include "cylcast/distributed.h"

#include <memory>

#include "api/guard.h"
#include "cylcast/scene.h"
#include "session/scene_data.h"
#include "split/share.h"

namespace cylcast::api {

Scene split_scene(const Scene &share, Exchange &exchange) {
    return guarded([&] {
        auto data = std::make_shared<Scene::Data>();
        data->source = share.data().source;
        data->report = share.data().report;
        data->scene = split_by_space(share.data().scene, exchange);
        return Scene(std::move(data));
    });
}

}  // namespace cylcast::api
