// The obstacle map: an OctoMap (probabilistic updates, free space along the rays) inside
// fixed bounds, with a dense export for the VoxelGrid message.
#pragma once

#include <octomap/OcTree.h>

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>
#include <vector>

namespace euroc_vision {

struct MapConfig {
  double resolution = 0.01;
  Eigen::Vector3d min{-1.1, -1.1, -0.05};
  Eigen::Vector3d max{1.1, 1.1, 1.5};
  // The table top (z = 0) is solid below: cells under z = 0 inside the table's extent
  // are occupied from the start and never cleared; above it the table is not mapped.
  double table_size_x = 2.0;
  double table_size_y = 2.0;
  double prob_hit = 0.7;
  double prob_miss = 0.4;
  double clamp_min = 0.12;
  double clamp_max = 0.97;
  // Rays to points that only clear (table hits) stop this far short of the point.
  double clear_shortening = 0.001;
  // A ray of a view does not clear an occupied cell within this many cells (Chebyshev) of
  // one of that view's own hit cells: the ray passes by a surface that the view sees, and
  // within the depth noise and the pose error of the view it may as well have ended on it
  // (rays grazing a face, or the far edge of a top face, cleared the cells that earlier
  // views had seen there). 0: every ray clears all the cells it crosses.
  int surface_guard = 1;
};

class OccupancyMap {
 public:
  enum Cell : uint8_t { FREE = 0, OCCUPIED = 1, UNKNOWN = 2 };

  explicit OccupancyMap(const MapConfig& config);

  void reset();
  const MapConfig& config() const { return config_; }

  // One view: `hits` are surface points (occupied, free space along the ray from `origin`),
  // `clear_only` are points whose ray clears space but which are not obstacles (the table
  // top; the caller puts them on the table plane, so that the noise of the measured table
  // neither clears cells of the table nor leaves the layer above it unknown). Points
  // outside the bounds clear their ray's part inside the bounds.
  void insert(const std::vector<Eigen::Vector3d>& hits,
              const std::vector<Eigen::Vector3d>& clear_only, const Eigen::Vector3d& origin);

  // Marks every cell whose centre is inside the box (centre pose, full edges) free.
  // Returns the number of cells changed.
  size_t clearBox(const Eigen::Isometry3d& box_pose, const Eigen::Vector3d& size);

  Cell cellAt(const Eigen::Vector3d& p) const;

  // Dense grid over the bounds, x fastest (data[ix + nx * (iy + ny * iz)]).
  void toVoxelGrid(Eigen::Vector3d* origin, std::array<uint32_t, 3>* dims,
                   std::vector<uint8_t>* data) const;

  // octomap::OcTree::writeBinaryData.
  std::string binaryData() const;

  size_t occupiedLeafCount() const;
  const octomap::OcTree& tree() const { return *tree_; }

 private:
  bool inBounds(const octomap::point3d& p) const;
  bool protectedCell(const octomap::point3d& centre) const;
  void addTableBase();

  MapConfig config_;
  std::unique_ptr<octomap::OcTree> tree_;
};

}  // namespace euroc_vision
