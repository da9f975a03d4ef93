#include "robobim/mission/scan_parameters.h"

#include "robobim/quality/scan_model.h"

namespace robobim {
namespace mission {

ScanParameterTable optimiseScanParameterTable(const quality::ScanModel& model, const quality::OptimizerParams& params,
                                              const std::vector<double>& distances,
                                              const std::function<void(size_t, size_t)>& progress) {
  ScanParameterTable t;
  for (size_t k = 0; k < distances.size(); ++k) {
    const quality::OptimizerResult r = quality::optimizeScanParameters(model, distances[k], params);
    ScanParameterEntry e;
    e.wall_distance = distances[k];
    e.speed = r.setting.speed;
    e.gimbal_rate = r.setting.gimbal.rate;
    e.sweep_min = r.setting.gimbal.min;
    e.sweep_max = r.setting.gimbal.max;
    e.gimbal_hold = r.setting.gimbal.hold;
    e.density = r.evaluation.density;
    e.uniformity = r.evaluation.uniformity;
    e.coverage = r.evaluation.coverage;
    e.feasible = r.feasible;
    t.add(e);
    if (progress) progress(k + 1, distances.size());
  }
  return t;
}

}  // namespace mission
}  // namespace robobim
