// Scan-quality report -> robobim/ScanQuality and its rviz heat map.
#pragma once

#include "robobim/quality/surface_quality.h"

#include <robobim/ScanQuality.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

namespace robobim {
namespace ros_adapter {

robobim::ScanQuality toMsg(const quality::QualityReport& report, const quality::QualityParams& params,
                           const std_msgs::Header& header);
// Per surface: one thin cube per coverage cell coloured by its points
// (blue few -> red many; grey below min_points_per_cell) and a text label.
visualization_msgs::MarkerArray coverageMarkers(const quality::QualityReport& report,
                                                const quality::QualityParams& params,
                                                const std_msgs::Header& header, double alpha);

}  // namespace ros_adapter
}  // namespace robobim
