// gtest on the ICP refinement alone (refineByIcp), ours and PCL's IterativeClosestPoint
// (LocateParams::icp_impl), on a synthetic case: the whole surface of a box moved off the
// model by 1 cm and 3 degrees is brought back.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "euroc_vision/locate.h"
#include "euroc_vision/shapes.h"

using namespace euroc_vision;

namespace {

class IcpImpl : public ::testing::TestWithParam<std::string> {};

TEST_P(IcpImpl, BringsAMovedModelBack) {
  Shape box;
  box.type = Shape::BOX;
  box.size = Eigen::Vector3d(0.08, 0.04, 0.02);  // no symmetry the motion could slip into
  const CloudN::Ptr model = modelCloud({box}, 0.001);
  ASSERT_GT(model->size(), 1000u);
  // The scene: the box sampled more sparsely, off the model's lattice (a copy of its points
  // would lock onto the lattice one step off), at the true pose (1 cm, 3 deg, a skew axis).
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized())
                       .toRotationMatrix();
  truth.translation() = Eigen::Vector3d(0.006, -0.008, 0.0);  // 1 cm
  CloudN scene;
  for (PointN p : *modelCloud({box}, 0.0027)) {
    const Eigen::Vector3d q = truth * Eigen::Vector3d(p.x, p.y, p.z);
    p.x = static_cast<float>(q.x());
    p.y = static_cast<float>(q.y());
    p.z = static_cast<float>(q.z());
    scene.push_back(p);
  }
  LocateParams params = defaultLocateParams(true);
  params.icp_impl = GetParam();
  params.icp_iterations = 40;
  // The coarse stage's distance, then the dense stage's two (as the Aligner runs them).
  const double d = params.icp_max_correspondence;
  const Eigen::Isometry3d T =
      refineByIcp(scene, *model, Eigen::Isometry3d::Identity(), params, {d, d / 2, d / 4});
  EXPECT_LT((T.translation() - truth.translation()).norm() * 1000, 1.0);
  EXPECT_LT(Eigen::AngleAxisd(truth.linear().transpose() * T.linear()).angle() * 180 / M_PI, 0.2);
}

INSTANTIATE_TEST_SUITE_P(OwnAndPcl, IcpImpl, ::testing::Values("own", "pcl"));

}  // namespace
