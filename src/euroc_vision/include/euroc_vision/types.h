// Point and cloud types shared by the euroc_vision core.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

namespace euroc_vision {

using PointRGB = pcl::PointXYZRGB;
using CloudRGB = pcl::PointCloud<PointRGB>;
using PointN = pcl::PointNormal;
using CloudN = pcl::PointCloud<PointN>;

}  // namespace euroc_vision
