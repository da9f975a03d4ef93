#include "robobim/ros/quality_conversions.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace robobim {
namespace ros_adapter {
namespace {

std_msgs::ColorRGBA heat(double t, float alpha) {
  // Blue (few points) -> red (many), via green.
  t = std::min(1.0, std::max(0.0, t));
  std_msgs::ColorRGBA c;
  c.r = static_cast<float>(std::min(1.0, 2 * t));
  c.g = static_cast<float>(1.0 - std::fabs(2 * t - 1));
  c.b = static_cast<float>(std::max(0.0, 1 - 2 * t));
  c.a = alpha;
  return c;
}

}  // namespace

robobim::ScanQuality toMsg(const quality::QualityReport& rep, const quality::QualityParams& params,
                           const std_msgs::Header& header) {
  robobim::ScanQuality msg;
  msg.header = header;
  msg.points = static_cast<uint32_t>(rep.points);
  msg.cell_size = params.cell_size;
  msg.min_points_per_cell = params.min_points_per_cell;
  msg.mean_density = rep.mean_density;
  msg.mean_coverage = rep.mean_coverage;
  msg.mean_uniformity = rep.mean_uniformity;
  for (size_t i = 0; i < rep.surfaces.size(); ++i) {
    const auto& s = rep.surfaces[i];
    robobim::SurfaceQuality q;
    q.kind = static_cast<uint8_t>(s.kind);
    q.id = static_cast<uint32_t>(i);
    for (int k = 0; k < 4; ++k) q.plane[k] = s.plane[k];
    q.centroid.x = s.centroid.x();
    q.centroid.y = s.centroid.y();
    q.centroid.z = s.centroid.z();
    q.width = s.width;
    q.height = s.height;
    q.points = static_cast<uint32_t>(s.points);
    q.density = s.density;
    q.coverage = s.coverage;
    q.uniformity = s.uniformity;
    q.holes = s.holes;
    q.hole_area = s.hole_area;
    q.radii = s.radii;
    q.l_minus_t = s.l_minus_t;
    msg.surfaces.push_back(q);
  }
  return msg;
}

visualization_msgs::MarkerArray coverageMarkers(const quality::QualityReport& rep,
                                                const quality::QualityParams& params,
                                                const std_msgs::Header& header, double alpha) {
  visualization_msgs::MarkerArray markers;
  visualization_msgs::Marker clear;
  clear.action = visualization_msgs::Marker::DELETEALL;
  markers.markers.push_back(clear);
  const float a = static_cast<float>(alpha);
  for (size_t i = 0; i < rep.surfaces.size(); ++i) {
    const auto& s = rep.surfaces[i];
    // Heat map: one thin cube per coverage cell, coloured by its points
    // relative to the surface's covered-cell threshold x 10.
    visualization_msgs::Marker m;
    m.header = header;
    m.ns = "coverage";
    m.id = static_cast<int>(i);
    m.type = visualization_msgs::Marker::CUBE_LIST;
    m.action = visualization_msgs::Marker::ADD;
    const double cs = params.cell_size;
    m.scale.x = cs * 0.95;
    m.scale.y = cs * 0.95;
    m.scale.z = 0.005;
    Eigen::Matrix3d R;
    R.col(0) = s.u_axis;
    R.col(1) = s.v_axis;
    R.col(2) = s.u_axis.cross(s.v_axis);
    const Eigen::Quaterniond qr(R);
    m.pose.orientation.x = qr.x();
    m.pose.orientation.y = qr.y();
    m.pose.orientation.z = qr.z();
    m.pose.orientation.w = qr.w();
    m.pose.position.x = s.window_origin.x();
    m.pose.position.y = s.window_origin.y();
    m.pose.position.z = s.window_origin.z();
    const double full = 10.0 * params.min_points_per_cell;
    for (int v = 0; v < s.cells_v; ++v)
      for (int u = 0; u < s.cells_u; ++u) {
        const unsigned c = s.cell_counts[static_cast<size_t>(v) * s.cells_u + u];
        geometry_msgs::Point p;
        p.x = (u + 0.5) * cs;
        p.y = (v + 0.5) * cs;
        m.points.push_back(p);
        std_msgs::ColorRGBA col = heat(c / full, a);
        if (c < params.min_points_per_cell) col.r = col.g = col.b = 0.15f, col.a = a;
        m.colors.push_back(col);
      }
    markers.markers.push_back(m);
    visualization_msgs::Marker t;
    t.header = header;
    t.ns = "labels";
    t.id = static_cast<int>(i);
    t.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    t.action = visualization_msgs::Marker::ADD;
    t.pose.position.x = s.centroid.x();
    t.pose.position.y = s.centroid.y();
    t.pose.position.z = s.centroid.z() + 0.2;
    t.pose.orientation.w = 1;
    t.scale.z = 0.15;
    t.color.r = t.color.g = t.color.b = t.color.a = 1.0f;
    std::ostringstream label;
    label.precision(3);
    label << quality::toString(s.kind) << " " << i << ": " << static_cast<long>(s.density) << " pts/m2, cov "
          << s.coverage << ", U " << s.uniformity << ", holes " << s.holes;
    t.text = label.str();
    markers.markers.push_back(t);
  }
  return markers;
}

}  // namespace ros_adapter
}  // namespace robobim
