// The accuracy measures the benchmarks and the simulator rostest rely on.
#include <gtest/gtest.h>

#include "robobim/deskew/evaluation.h"
#include "robobim/deskew/synthetic_sweep.h"
#include "deskew_test_util.h"

#include <random>

using namespace robobim::deskew;

TEST(Evaluation, FindsTheWallsOfARoomInTrueHits) {
  const auto room = boxRoom(-2, 6, -3, 4, 2.8);
  const SensorChain chain = test_support::velodyneChain();
  const SyntheticSweep s = makeSweep(test_support::vlp32c(), room, 0.0, [&](double) {
    return test_support::planarPose(1, 0.5, 0.2) * chain.baseTSensor(0.0);
  });
  const auto walls = findTruePlanes(s.truth, 500, 6, 1e-4, /*vertical_only=*/true);
  ASSERT_EQ(walls.size(), 4u);  // floor and ceiling are not vertical
  size_t total = 0;
  for (const auto& w : walls) {
    EXPECT_LT(std::abs(w.normal.z()), 1e-6);
    bool matches = false;
    for (const auto& p : room) matches |= std::abs(std::abs(w.normal.dot(p.n)) - 1) < 1e-6 && std::abs(std::abs(w.d) - std::abs(p.d)) < 1e-4;
    EXPECT_TRUE(matches) << "n " << w.normal.transpose() << " d " << w.d;
    total += w.indices.size();
    EXPECT_LT(planeRms(s.truth, w.indices), 1e-6);
  }
  EXPECT_GT(total, s.truth.size() / 3);
}

TEST(Evaluation, PlaneRmsIsTheThicknessAndErrorsHaveTheirPercentile) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.01);
  std::uniform_real_distribution<double> u(-2, 2);
  std::vector<Eigen::Vector3d> pts;
  std::vector<std::uint32_t> idx;
  for (std::uint32_t i = 0; i < 20000; ++i) {
    pts.emplace_back(3.0 + noise(rng), u(rng), u(rng));
    idx.push_back(i);
  }
  pts.emplace_back(std::numeric_limits<double>::quiet_NaN(), 0, 0);
  idx.push_back(20000);
  size_t used = 0;
  EXPECT_NEAR(planeRms(pts, idx, &used), 0.01, 5e-4);
  EXPECT_EQ(used, 20000u);

  std::vector<Eigen::Vector3d> a(1000, Eigen::Vector3d::Zero()), b = a;
  for (size_t i = 0; i < b.size(); ++i) b[i].x() = (i < 990) ? 0.001 : 0.1;  // 1 % large errors
  const auto e = pointErrors(a, b);
  EXPECT_EQ(e.n, 1000u);
  EXPECT_NEAR(e.p99, 0.001, 1e-12);
  EXPECT_NEAR(e.max, 0.1, 1e-12);
  EXPECT_NEAR(e.rms, std::sqrt((990 * 1e-6 + 10 * 0.01) / 1000), 1e-12);
}
