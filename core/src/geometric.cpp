// The geometric design's characteristic equation (extjac.augmenters.geometric).
#include "extjac/bindings.hpp"

namespace extjac {

void bind_geometric(nanobind::module_ &) {}

}  // namespace extjac
