#include "euroc_vision/view.h"

#include <pcl/common/transforms.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace euroc_vision {
namespace {

// The log's account of a view correction C (the fit's, or the prior it kept).
std::string correctionNote(const ViewCorrection& vc, const Eigen::Isometry3d& C, bool refit) {
  std::ostringstream os;
  os.precision(3);
  os << (refit ? "refit: " : "") << (vc.ok ? "" : "kept (") << (vc.ok ? "" : vc.why)
     << (vc.ok ? "" : ") ") << C.translation().norm() * 1000.0 << " mm, "
     << Eigen::AngleAxisd(C.linear()).angle() * 180.0 / M_PI << " deg (x y z "
     << C.translation().x() * 1000.0 << " " << C.translation().y() * 1000.0 << " "
     << C.translation().z() * 1000.0 << " mm, yaw "
     << std::atan2(C.linear()(1, 0), C.linear()(0, 0)) * 180.0 / M_PI << " deg); robot "
     << vc.robot_points << " pts rms " << vc.robot_rms_before * 1000.0 << " -> "
     << vc.robot_rms_after * 1000.0 << " mm, table rms " << vc.table_rms_before * 1000.0 << " -> "
     << vc.table_rms_after * 1000.0 << " mm" << (vc.ok && !vc.why.empty() ? " (" : "")
     << (vc.ok ? vc.why : "") << (vc.ok && !vc.why.empty() ? ")" : "");
  return os.str();
}

// The camera's believed pose is off by the calibration errors: the table and the robot in
// this view tell by how much (the prior kept for a view where they do not). A refit starts
// from the believed pose and is judged against it.
void correctView(const ViewInput& in, const SensorConfig& sensor, ProcessedView* out) {
  const ViewCorrection vc = fitViewCorrection(
      *out->cloud, sensor.correct_with_robot ? in.robot : std::vector<Primitive>{}, in.table_size_x,
      in.table_size_y, in.refit_correction ? Eigen::Isometry3d::Identity() : in.prior,
      sensor.correction);
  const Eigen::Isometry3d C = vc.ok ? vc.correction : in.prior;
  out->corrected = vc.ok;
  out->correction = C;
  pcl::transformPointCloud(*out->cloud, *out->cloud, C.matrix().cast<float>());
  out->T_world_depth = C * out->T_world_depth;
  out->correction_note = correctionNote(vc, C, in.refit_correction);
}

// The cloud without the robot (its points to `on_robot`) and the held object: their rays
// clear space, they are not obstacles.
CloudRGB::Ptr withoutRobot(const CloudRGB& cloud, const ViewInput& in, const SensorConfig& sensor,
                           const ViewSettings& settings, CloudRGB* on_robot,
                           size_t* held_colour_removed) {
  CloudRGB::Ptr free_robot = removeInside(cloud, in.robot, sensor.self_filter_margin, on_robot);
  CloudRGB::Ptr scene = removeInside(*free_robot, in.held, settings.held_margin);
  *held_colour_removed = 0;
  if (in.held.empty() || !(settings.held_colour_margin >= 0.0) || !in.held_colour) return scene;
  // What the model misses of the held object (its real pose in the fingers is off the
  // model, e.g. a handle turned by its weight): its colour within the model's reach of the
  // TCP (points that would stay in the object cloud in mid-air, and in the map).
  double reach = 0.0;
  for (const auto& h : in.held)
    reach = std::max(reach, (h.pose.translation() - in.tcp).norm() + boundingRadius(h));
  const size_t before = scene->size();
  scene = removeColourNear(*scene, in.held_class, in.tcp, reach + settings.held_colour_margin);
  *held_colour_removed = before - scene->size();
  return scene;
}

// The map's rays: the points above the table are hits; table points clear their ray up to
// the table plane (not to the noisy measured point), robot points up to the robot, and the
// pixels without a return up to the range or the map's bounds.
void mapRays(const ViewInput& in, const SensorConfig& sensor, const ViewSettings& settings,
             const CloudRGB& above, const CloudRGB& table, const CloudRGB& on_robot,
             ProcessedView* out) {
  out->hits.reserve(above.size());
  for (const auto& p : above) out->hits.emplace_back(p.x, p.y, p.z);
  const Eigen::Vector3d origin = out->origin;
  const Eigen::Vector3d pn = out->plane.coefficients.head<3>();
  for (const auto& p : table) {
    const Eigen::Vector3d d = Eigen::Vector3d(p.x, p.y, p.z) - origin;
    const double denom = pn.dot(d);
    double t = 1.0;
    if (std::abs(denom) > 1e-9) t = -(pn.dot(origin) + out->plane.coefficients.w()) / denom;
    if (t > 0.0 && t < 1.5) out->clear_only.push_back(origin + t * d);
  }
  for (const auto& p : on_robot) out->clear_only.emplace_back(p.x, p.y, p.z);
  const std::vector<Eigen::Vector3d> missing =
      missingRayEnds(out->depth, in.k_depth, out->T_world_depth, sensor.max_range,
                     settings.free_ray_stride, &in.map_bounds, in.map_resolution);
  out->clear_only.insert(out->clear_only.end(), missing.begin(), missing.end());
}

// The first colour class of the point, or classes.end().
std::map<std::string, ColorClass>::const_iterator classOf(
    const std::map<std::string, ColorClass>& classes, const PointRGB& p) {
  for (auto it = classes.begin(); it != classes.end(); ++it)
    if (inColorClass(it->second, p.r, p.g, p.b)) return it;
  return classes.end();
}

// The object cloud of the view: its coloured points above the table, voxelized; and their
// count per colour class.
void objectPoints(const CloudRGB& above, const std::map<std::string, ColorClass>& classes,
                  double leaf, ProcessedView* out) {
  CloudRGB::Ptr coloured(new CloudRGB);
  for (const auto& p : above)
    if (classOf(classes, p) != classes.end()) coloured->push_back(p);
  out->objects = voxelize(*coloured, leaf);
  for (const auto& p : *out->objects) {
    const auto it = classOf(classes, p);
    if (it != classes.end()) ++out->counts[it->first];
  }
}

// The map cells of the primitives (their bounding boxes, grown by margin) free.
void clearPrimitives(const std::vector<Primitive>& prims, double margin, OccupancyMap* map) {
  for (const auto& h : prims) {
    Eigen::Vector3d size = h.type == Shape::BOX ? h.size
                           : h.type == Shape::CYLINDER
                               ? Eigen::Vector3d(2 * h.radius, 2 * h.radius, h.length)
                               : Eigen::Vector3d::Constant(2 * h.radius);
    map->clearBox(h.pose, size + Eigen::Vector3d::Constant(2 * margin));
  }
}

}  // namespace

ProcessedView processView(const ViewInput& in, const SensorConfig& sensor,
                          const ViewSettings& settings) {
  ProcessedView out;
  out.depth = averageDepth(in.depth, (static_cast<int>(in.depth.size()) + 1) / 2);
  out.k_depth = in.k_depth;
  out.T_world_depth = in.T_world_depth;
  out.cloud =
      depthToCloud(out.depth, in.k_depth, in.T_world_depth, &in.rgb, &in.k_rgb, in.T_rgb_depth,
                   sensor.min_range, sensor.max_range, sensor.occlusion_tolerance);
  out.correction_note = "off";
  if (sensor.correct_view) correctView(in, sensor, &out);
  CloudRGB on_robot;  // their rays clear space up to the robot
  const CloudRGB::Ptr scene =
      withoutRobot(*out.cloud, in, sensor, settings, &on_robot, &out.held_colour_removed);
  out.robot_points = on_robot.size();
  const double sx = in.table_size_x, sy = in.table_size_y;
  out.plane = fitTablePlane(*scene, sx, sy, 0.05, sensor.table_height / 2, 200, 0.06);
  CloudRGB above, table;
  splitTable(*scene, out.plane, sensor.table_height, sx + 0.04, sy + 0.04, &above, &table);
  out.table_points = table.size();
  // The depth noise as the object cloud will have it (voxelized alike): locate's inlier
  // distance grows with it.
  out.noise = planeNoise(table, out.plane, sensor.leaf, 50);
  out.origin = out.T_world_depth.translation();
  mapRays(in, sensor, settings, above, table, on_robot, &out);
  objectPoints(above, in.classes, sensor.leaf, &out);
  return out;
}

void insertView(const ProcessedView& view, const std::vector<Primitive>& robot,
                const std::vector<Primitive>& held, const ViewSettings& settings,
                OccupancyMap* map) {
  map->insert(view.hits, view.clear_only, view.origin);
  clearPrimitives(robot, settings.robot_clear_margin, map);
  clearPrimitives(held, settings.held_margin, map);
}

void mergeView(const ProcessedView& view, const Eigen::Isometry3d& prior, bool clear_previous,
               const SensorConfig& sensor, CloudRGB::Ptr* cloud, size_t* stale) {
  *stale = 0;
  if (clear_previous) {
    cloud->reset(new CloudRGB);
  } else if (!(*cloud)->empty()) {
    if (view.corrected)
      pcl::transformPointCloud(**cloud, **cloud,
                               (view.correction * prior.inverse()).matrix().cast<float>());
    *cloud =
        removeSeenThrough(**cloud, view.depth, view.k_depth, view.T_world_depth, sensor.min_range,
                          sensor.max_range, sensor.stale_tolerance, sensor.stale_margin, stale);
  }
  **cloud += *view.objects;
  if (!clear_previous && (*cloud)->size() != view.objects->size())
    *cloud = voxelize(**cloud, sensor.leaf);
}

bool tooNoisy(const ProcessedView& view, const SensorConfig& sensor, std::string* why) {
  if (sensor.max_table_noise <= 0.0 || !view.plane.fitted ||
      view.table_points < kNoiseTablePoints || !(view.noise > sensor.max_table_noise))
    return false;
  std::ostringstream os;
  os << "frames too noisy: the table's depth noise is " << view.noise * 1000.0 << " mm (at most "
     << sensor.max_table_noise * 1000.0 << " mm, over " << view.table_points << " points)";
  *why = os.str();
  return true;
}

LocateParams viewLocateParams(const SensorConfig& sensor, double noise,
                              const Eigen::Vector4d& support) {
  LocateParams lp = sensor.locate;
  lp.decision_threshold = std::max(lp.inlier_threshold, sensor.inlier_noise_factor * noise);
  if (sensor.rest_on_table && support.head<3>().norm() > 0.5) {
    lp.support_normal = support.head<3>();
    lp.support_offset = support.w();
  }
  return lp;
}

}  // namespace euroc_vision
