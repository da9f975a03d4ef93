// The scan-parameter table of step 2 from the quality module's scan model
// and optimiser (`robobim scan-params`): one optimised setting per wall
// distance. Library robobim_mission_quality (links robobim_quality).
#pragma once

#include "robobim/mission/scan_plan.h"

#include <functional>
#include <vector>

namespace robobim {
namespace quality {
class ScanModel;
struct OptimizerParams;
}  // namespace quality
namespace mission {

// Runs optimizeScanParameters at each distance (seconds to minutes each:
// cache the result with ScanParameterTable::toYaml). progress(done, total).
ScanParameterTable optimiseScanParameterTable(const quality::ScanModel& model, const quality::OptimizerParams& params,
                                              const std::vector<double>& distances,
                                              const std::function<void(size_t, size_t)>& progress = {});

}  // namespace mission
}  // namespace robobim
