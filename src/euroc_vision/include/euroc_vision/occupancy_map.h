// The obstacle map: an OctoMap (probabilistic updates, free space along the rays) inside
// fixed bounds, with a dense export for the VoxelGrid message.
#pragma once

#include <octomap/OcTree.h>

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>
#include <unordered_set>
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
  // OctoMap's update probabilities and clamping bounds (the node's values: config/vision.yaml,
  // map_*). clamp_min bounds how sure the map gets of free space: at 0.4 one hit of a view
  // outweighs it (log-odds -0.41 + 0.85 > 0), so an obstacle that appears where earlier
  // views saw free space is occupied after the first view of it, and a cell seen so once
  // stays occupied after one ray that passes it (OctoMap's own 0.12 takes three views).
  double prob_hit = 0.7;
  double prob_miss = 0.4;
  double clamp_min = 0.4;
  double clamp_max = 0.97;
  // Rays to points that only clear (table hits) stop this far short of the point.
  double clear_shortening = 0.001;
  // A ray of a view does not clear an occupied cell within this many cells (Chebyshev) of
  // one of that view's own hit cells: the ray passes by a surface that the view sees, and
  // within the depth noise and the pose error of the view it may as well have ended on it
  // (else rays grazing a face, or passing the far edge of a top face, clear the cells that
  // other views saw there). 0: every ray clears all the cells it crosses.
  int surface_guard = 1;
};

// Why the probabilities of a config cannot make a map ("" when they can): each in (0, 1),
// a hit above 0.5 and a miss below it, clamp_min <= 0.5 <= clamp_max.
std::string mapProbabilitiesProblem(const MapConfig& config);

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
  // Marks every cell whose centre is inside the box occupied, at the upper clamping bound:
  // an object set down where the map had seen free space, whose sides and inside no view
  // sees (a ray ends on its top; the cells below keep their old free state). Cells of the
  // table base are left as they are. Returns the number of cells changed.
  size_t fillBox(const Eigen::Isometry3d& box_pose, const Eigen::Vector3d& size);

  Cell cellAt(const Eigen::Vector3d& p) const;

  // Dense grid over the bounds, x fastest (data[ix + nx * (iy + ny * iz)]).
  void toVoxelGrid(Eigen::Vector3d* origin, std::array<uint32_t, 3>* dims,
                   std::vector<uint8_t>* data) const;

  // octomap::OcTree::writeBinaryData.
  std::string binaryData() const;
  // The same bytes, written straight into `out` (replaced).
  void binaryData(std::vector<int8_t>* out) const;

  size_t occupiedLeafCount() const;
  const octomap::OcTree& tree() const;

 private:
  // Per cell of the dense arrays (cells_): the Cell in the low two bits, and whether the
  // tree's log-odds sit at a clamping bound (an update towards it changes nothing).
  enum : uint8_t { CELL_MASK = 3, AT_MIN = 4, AT_MAX = 8 };
  // Per cell, during one insert (marks_).
  enum : uint8_t { FREE_MARK = 1, OCC_MARK = 2, GUARD_MARK = 4, HIT_END = 8, CLEAR_END = 16 };

  bool inBounds(const octomap::point3d& p) const;
  // clearBox and fillBox.
  size_t setBox(const Eigen::Isometry3d& box_pose, const Eigen::Vector3d& size, bool occupied);
  // One cell to the clamping bound of its state; false if it was there already.
  bool setCell(const octomap::point3d& p, bool occupied);
  bool protectedCell(const octomap::point3d& centre) const;
  void addTableBase();
  void flushInner() const;
  // The dense index of a key; false outside the dense box.
  bool indexOf(const octomap::OcTreeKey& k, size_t* i) const {
    const unsigned x = static_cast<unsigned>(k[0]) - key_lo_[0];
    const unsigned y = static_cast<unsigned>(k[1]) - key_lo_[1];
    const unsigned z = static_cast<unsigned>(k[2]) - key_lo_[2];
    if (x >= n_[0] || y >= n_[1] || z >= n_[2]) return false;
    *i = x + static_cast<size_t>(n_[0]) * (y + static_cast<size_t>(n_[1]) * z);
    return true;
  }
  octomap::OcTreeKey keyOf(size_t i) const;
  // The mirror of a node the tree just wrote.
  void mirror(size_t i, octomap::OcTreeNode* n);
  // updateNode(key of i, occupied, lazy) for a cell not at the bound it moves towards.
  void update(size_t i, bool occupied);
  // insert's steps. The cells of the ray from origin to end (the end cell left out) in the
  // bounds get FREE_MARK (free_list_).
  void castFree(const octomap::point3d& origin, const octomap::point3d& end, octomap::KeyRay* ray);
  // One ray per end cell (a 640x480 view ends in far fewer cells than pixels): true for the
  // first end in the cell of `key` (marked `bit`; ends outside the dense box in `outside`).
  bool firstEnd(const octomap::OcTreeKey& key, uint8_t bit, std::unordered_set<uint64_t>* outside,
                size_t* i, bool* in_box);
  // The hits' cells in the bounds get OCC_MARK (occupied_list_, or occupied_outside outside
  // the dense box), their rays FREE_MARK.
  void markHits(const std::vector<Eigen::Vector3d>& hits, const octomap::point3d& origin,
                octomap::KeyRay* ray, std::vector<octomap::OcTreeKey>* occupied_outside);
  // The clear-only points' rays, shortened by clear_shortening, and their end cells get
  // FREE_MARK.
  void markClearOnly(const std::vector<Eigen::Vector3d>& clear_only, const Eigen::Vector3d& origin,
                     octomap::KeyRay* ray);
  // GUARD_MARK within surface_guard cells of every OCC_MARK cell.
  void markSurfaceGuard();
  // The marked cells' updates (free, then occupied); true if any cell changed.
  bool applyMarks(const std::vector<octomap::OcTreeKey>& occupied_outside);

  MapConfig config_;
  std::unique_ptr<octomap::OcTree> tree_;
  mutable bool inner_dirty_ = false;  // leaves changed since the last updateInnerOccupancy
  // The dense box: keys key_lo_ + [0, n_) on each axis, one cell of margin around the keys
  // of the bounds (x fastest). It holds every cell that the map ever writes.
  std::array<unsigned, 3> key_lo_{}, n_{};
  // Per axis and offset in the box: the cell centre inside the bounds on that axis, and
  // inside the table base's extent on that axis (protectedCell is a product of the axes).
  std::array<std::vector<uint8_t>, 3> axis_bounds_, axis_table_;
  // Per axis: for each index of the VoxelGrid, the box offset of its cell, or -1.
  std::array<std::vector<int>, 3> voxel_offset_;
  bool voxel_copy_ = false;  // the VoxelGrid is a copy of the dense cells (see reset)
  std::vector<uint8_t> cells_, marks_;
  // The tree's leaf of each cell once it exists (nodes stay where they are: the map never
  // prunes or deletes), so that an update of a known cell does not search the tree.
  std::vector<octomap::OcTreeNode*> nodes_;
  std::vector<size_t> free_list_, occupied_list_;  // insert's unique cells, reused
};

}  // namespace euroc_vision
