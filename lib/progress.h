#pragma once

#include <functional>
#include <string_view>

namespace plumb {

// Tells the caller how far a long stage has got: `done` of `total` units (images, pairs,
// strips) of the stage named `stage` ("features", "matching", "warp", ...). Stages call it
// with done = 0 when they start and done = total when they finish. It may be called from
// several threads at once, so an implementation must be thread-safe; an empty function
// means nobody is listening.
using Progress = std::function<void(std::string_view stage, int done, int total)>;

}  // namespace plumb
