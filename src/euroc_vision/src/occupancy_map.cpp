#include "euroc_vision/occupancy_map.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

namespace euroc_vision {
namespace {

uint64_t packKey(const octomap::OcTreeKey& k) {
  return static_cast<uint64_t>(k[0]) | static_cast<uint64_t>(k[1]) << 16 |
         static_cast<uint64_t>(k[2]) << 32;
}

// The bytes of OccupancyOcTreeBase::writeBinaryData without a stream: per node with
// children, depth first, two bytes with two bits per child (children 0-3 in the first,
// child i's pair from bit 2 * (i % 4) up, as a number: 0 unknown, 1 free, 2 occupied,
// 3 has children).
void appendBinary(const octomap::OcTree& tree, const octomap::OcTreeNode* node,
                  std::vector<int8_t>* out) {
  unsigned bits = 0;
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(node, i)) continue;
    const octomap::OcTreeNode* c = tree.getNodeChild(node, i);
    const unsigned code = tree.nodeHasChildren(c) ? 3u : tree.isNodeOccupied(c) ? 2u : 1u;
    bits |= code << (2 * i);
  }
  out->push_back(static_cast<int8_t>(static_cast<uint8_t>(bits & 0xff)));
  out->push_back(static_cast<int8_t>(static_cast<uint8_t>(bits >> 8)));
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(node, i)) continue;
    const octomap::OcTreeNode* c = tree.getNodeChild(node, i);
    if (tree.nodeHasChildren(c)) appendBinary(tree, c, out);
  }
}

}  // namespace

std::string mapProbabilitiesProblem(const MapConfig& c) {
  const auto open01 = [](double p) { return p > 0.0 && p < 1.0; };
  if (!open01(c.prob_hit) || !open01(c.prob_miss) || !open01(c.clamp_min) || !open01(c.clamp_max))
    return "every probability must lie strictly between 0 and 1";
  if (!(c.prob_hit > 0.5)) return "prob_hit must be above 0.5 (a hit is evidence of a surface)";
  if (!(c.prob_miss < 0.5)) return "prob_miss must be below 0.5 (a ray is evidence of free space)";
  if (!(c.clamp_min <= 0.5 && c.clamp_max >= 0.5))
    return "clamp_min must be at most 0.5 and clamp_max at least 0.5";
  return "";
}

OccupancyMap::OccupancyMap(const MapConfig& config) : config_(config) { reset(); }

void OccupancyMap::reset() {
  tree_.reset(new octomap::OcTree(config_.resolution));
  tree_->setProbHit(config_.prob_hit);
  tree_->setProbMiss(config_.prob_miss);
  tree_->setClampingThresMin(config_.clamp_min);
  tree_->setClampingThresMax(config_.clamp_max);
  inner_dirty_ = false;

  // The dense box: the keys of begin_leafs_bbx over the bounds (as float points), one more
  // on each side.
  const octomap::point3d bmin(config_.min.x(), config_.min.y(), config_.min.z());
  const octomap::point3d bmax(config_.max.x(), config_.max.y(), config_.max.z());
  const octomap::OcTreeKey kmin = tree_->coordToKey(bmin), kmax = tree_->coordToKey(bmax);
  const double r = config_.resolution;
  const double leaf = tree_->getNodeSize(static_cast<unsigned>(tree_->getTreeDepth()));
  const double table_half[2] = {config_.table_size_x / 2, config_.table_size_y / 2};
  for (int a = 0; a < 3; ++a) {
    key_lo_[a] = static_cast<unsigned>(kmin[a]) - 1;
    n_[a] = static_cast<unsigned>(kmax[a]) - static_cast<unsigned>(kmin[a]) + 3;
    axis_bounds_[a].assign(n_[a], 0);
    axis_table_[a].assign(n_[a], 0);
    for (unsigned j = 0; j < n_[a]; ++j) {
      // keyToCoord(OcTreeKey) as the point3d (float) that inBounds and protectedCell see.
      const float c =
          static_cast<float>(tree_->keyToCoord(static_cast<octomap::key_type>(key_lo_[a] + j)));
      axis_bounds_[a][j] = c >= config_.min[a] && c < config_.max[a];
      axis_table_[a][j] = a == 2 ? c < 0.0 : std::abs(c) < table_half[a];
    }
    // The VoxelGrid index of each leaf key, as toVoxelGrid's leaf iteration computes it.
    const uint32_t dim =
        static_cast<uint32_t>(std::ceil((config_.max[a] - config_.min[a]) / r - 1e-9));
    voxel_offset_[a].assign(dim, -1);
    size_t mapped = 0;
    for (unsigned k = kmin[a]; k <= kmax[a]; ++k) {
      const float c = static_cast<float>(tree_->keyToCoord(static_cast<octomap::key_type>(k)));
      const long v = std::lround((static_cast<double>(c) - leaf / 2 - config_.min[a]) / r);
      if (v < 0 || v >= static_cast<long>(dim)) continue;
      voxel_offset_[a][v] = static_cast<int>(k - key_lo_[a]);
      ++mapped;
    }
    // Each voxel of one key, the keys one after the other (bounds on the grid of the cells):
    // the grid is a copy of the dense cells. Otherwise (bounds half a cell off the grid,
    // where rounding may put two keys on one voxel) toVoxelGrid iterates over the leaves.
    bool contiguous = mapped == dim && dim > 0 && voxel_offset_[a][0] >= 0;
    for (size_t v = 0; contiguous && v < dim; ++v)
      contiguous = voxel_offset_[a][v] == voxel_offset_[a][0] + static_cast<int>(v);
    voxel_copy_ = (a == 0 || voxel_copy_) && contiguous;
  }

  const size_t cells = static_cast<size_t>(n_[0]) * n_[1] * n_[2];
  cells_.assign(cells, UNKNOWN);
  marks_.assign(cells, 0);
  nodes_.assign(cells, nullptr);
  addTableBase();
}

bool OccupancyMap::inBounds(const octomap::point3d& p) const {
  return p.x() >= config_.min.x() && p.y() >= config_.min.y() && p.z() >= config_.min.z() &&
         p.x() < config_.max.x() && p.y() < config_.max.y() && p.z() < config_.max.z();
}

bool OccupancyMap::protectedCell(const octomap::point3d& c) const {
  return c.z() < 0.0 && std::abs(c.x()) < config_.table_size_x / 2 &&
         std::abs(c.y()) < config_.table_size_y / 2;
}

octomap::OcTreeKey OccupancyMap::keyOf(size_t i) const {
  const size_t x = i % n_[0], yz = i / n_[0];
  const size_t y = yz % n_[1], z = yz / n_[1];
  return octomap::OcTreeKey(static_cast<octomap::key_type>(key_lo_[0] + x),
                            static_cast<octomap::key_type>(key_lo_[1] + y),
                            static_cast<octomap::key_type>(key_lo_[2] + z));
}

void OccupancyMap::mirror(size_t i, octomap::OcTreeNode* n) {
  if (n == nullptr) return;
  nodes_[i] = n;
  const float l = n->getLogOdds();
  uint8_t c = tree_->isNodeOccupied(n) ? OCCUPIED : FREE;
  // The comparisons of OccupancyOcTreeBase::updateNode's early abort.
  if (l <= tree_->getClampingThresMinLog()) c |= AT_MIN;
  if (l >= tree_->getClampingThresMaxLog()) c |= AT_MAX;
  cells_[i] = c;
}

void OccupancyMap::update(size_t i, bool occupied) {
  if (tree_->isChangeDetectionEnabled()) {
    mirror(i, tree_->updateNode(keyOf(i), occupied, true));
    return;
  }
  // What updateNode does (lazy_eval: the inner nodes wait) without its search: an existing
  // leaf is known, and a cell without one has none (every leaf in the box is mirrored), so
  // the new leaf starts at log-odds 0 (a new node's value) and takes the update.
  octomap::OcTreeNode* n = nodes_[i];
  if (n == nullptr) n = tree_->setNodeValue(keyOf(i), 0.0f, true);
  tree_->updateNodeLogOdds(n, occupied ? tree_->getProbHitLog() : tree_->getProbMissLog());
  mirror(i, n);
}

void OccupancyMap::flushInner() const {
  if (!inner_dirty_) return;
  tree_->updateInnerOccupancy();
  inner_dirty_ = false;
}

const octomap::OcTree& OccupancyMap::tree() const {
  flushInner();
  return *tree_;
}

void OccupancyMap::addTableBase() {
  const double r = config_.resolution;
  const float lmax = tree_->getClampingThresMaxLog();
  for (double z = config_.min.z() + r / 2; z < 0.0; z += r)
    for (double x = config_.min.x() + r / 2; x < config_.max.x(); x += r)
      for (double y = config_.min.y() + r / 2; y < config_.max.y(); y += r) {
        const octomap::point3d p(x, y, z);
        octomap::OcTreeKey key;
        if (!protectedCell(p) || !tree_->coordToKeyChecked(p, key)) continue;
        octomap::OcTreeNode* n = tree_->setNodeValue(key, lmax, true);
        size_t i;
        if (indexOf(key, &i)) mirror(i, n);
      }
  inner_dirty_ = true;
}

void OccupancyMap::castFree(const octomap::point3d& origin, const octomap::point3d& end,
                            octomap::KeyRay* ray) {
  if (!tree_->computeRayKeys(origin, end, *ray)) return;
  const uint8_t* bx = axis_bounds_[0].data();
  const uint8_t* by = axis_bounds_[1].data();
  const uint8_t* bz = axis_bounds_[2].data();
  for (const auto& k : *ray) {
    const unsigned x = static_cast<unsigned>(k[0]) - key_lo_[0];
    const unsigned y = static_cast<unsigned>(k[1]) - key_lo_[1];
    const unsigned z = static_cast<unsigned>(k[2]) - key_lo_[2];
    if (x >= n_[0] || y >= n_[1] || z >= n_[2] || !bx[x] || !by[y] || !bz[z]) continue;
    const size_t i = x + static_cast<size_t>(n_[0]) * (y + static_cast<size_t>(n_[1]) * z);
    if (marks_[i] & FREE_MARK) continue;
    marks_[i] |= FREE_MARK;
    free_list_.push_back(i);
  }
}

bool OccupancyMap::firstEnd(const octomap::OcTreeKey& key, uint8_t bit,
                            std::unordered_set<uint64_t>* outside, size_t* i, bool* in_box) {
  *in_box = indexOf(key, i);
  if (!*in_box) return outside->insert(packKey(key)).second;
  if (marks_[*i] & bit) return false;
  marks_[*i] |= bit;
  return true;
}

void OccupancyMap::markHits(const std::vector<Eigen::Vector3d>& hits,
                            const octomap::point3d& origin, octomap::KeyRay* ray,
                            std::vector<octomap::OcTreeKey>* occupied_outside) {
  std::unordered_set<uint64_t> ends_outside;
  for (const auto& h : hits) {
    const octomap::point3d p(h.x(), h.y(), h.z());
    octomap::OcTreeKey key;
    size_t i = 0;
    bool in_box = false;
    if (!tree_->coordToKeyChecked(p, key) || !firstEnd(key, HIT_END, &ends_outside, &i, &in_box))
      continue;
    if (inBounds(p)) {
      if (!in_box) {
        occupied_outside->push_back(key);
      } else if (!(marks_[i] & OCC_MARK)) {
        marks_[i] |= OCC_MARK;
        occupied_list_.push_back(i);
      }
    }
    castFree(origin, p, ray);
  }
}

void OccupancyMap::markClearOnly(const std::vector<Eigen::Vector3d>& clear_only,
                                 const Eigen::Vector3d& origin_e, octomap::KeyRay* ray) {
  const octomap::point3d origin(origin_e.x(), origin_e.y(), origin_e.z());
  std::unordered_set<uint64_t> ends_outside;
  for (const auto& c : clear_only) {
    const Eigen::Vector3d d = c - origin_e;
    const double len = d.norm();
    if (len <= config_.clear_shortening) continue;
    const Eigen::Vector3d e = origin_e + d * ((len - config_.clear_shortening) / len);
    const octomap::point3d p(e.x(), e.y(), e.z());
    octomap::OcTreeKey key;
    size_t i = 0;
    bool in_box = false;
    if (!tree_->coordToKeyChecked(p, key) || !firstEnd(key, CLEAR_END, &ends_outside, &i, &in_box))
      continue;
    castFree(origin, p, ray);
    // computeRayKeys leaves out the end cell (a point in bounds is in the box)
    if (inBounds(p) && in_box && !(marks_[i] & FREE_MARK)) {
      marks_[i] |= FREE_MARK;
      free_list_.push_back(i);
    }
  }
}

void OccupancyMap::markSurfaceGuard() {
  const int g = std::max(0, config_.surface_guard);
  if (g == 0) return;
  for (const size_t i : occupied_list_) {
    const long x = static_cast<long>(i % n_[0]), yz = static_cast<long>(i / n_[0]);
    const long y = yz % n_[1], z = yz / n_[1];
    const long x0 = std::max(0L, x - g), x1 = std::min<long>(n_[0] - 1, x + g);
    const long y0 = std::max(0L, y - g), y1 = std::min<long>(n_[1] - 1, y + g);
    const long z0 = std::max(0L, z - g), z1 = std::min<long>(n_[2] - 1, z + g);
    for (long zz = z0; zz <= z1; ++zz)
      for (long yy = y0; yy <= y1; ++yy) {
        uint8_t* row = &marks_[static_cast<size_t>(n_[0]) * (yy + static_cast<size_t>(n_[1]) * zz)];
        for (long xx = x0; xx <= x1; ++xx) row[xx] |= GUARD_MARK;
      }
  }
}

bool OccupancyMap::applyMarks(const std::vector<octomap::OcTreeKey>& occupied_outside) {
  const uint8_t* tx = axis_table_[0].data();
  const uint8_t* ty = axis_table_[1].data();
  const uint8_t* tz = axis_table_[2].data();
  bool changed = false;
  const size_t plane = static_cast<size_t>(n_[0]) * n_[1];
  for (const size_t i : free_list_) {
    const uint8_t m = marks_[i], c = cells_[i];
    // At the lower bound updateNode would leave it as it is (whatever the rules below say).
    if ((m & OCC_MARK) || (c & AT_MIN)) continue;
    const size_t z = i / plane;
    if (tz[z]) {  // below the table top: protectedCell?
      const size_t y = (i - z * plane) / n_[0], x = i - z * plane - y * n_[0];
      if (tx[x] && ty[y]) continue;
    }
    if ((m & GUARD_MARK) && (c & CELL_MASK) == OCCUPIED) continue;
    update(i, false);
    changed = true;
  }
  for (const size_t i : occupied_list_) {
    if (cells_[i] & AT_MAX) continue;
    update(i, true);
    changed = true;
  }
  for (const auto& k : occupied_outside) {
    tree_->updateNode(k, true, true);
    changed = true;
  }
  return changed;
}

void OccupancyMap::insert(const std::vector<Eigen::Vector3d>& hits,
                          const std::vector<Eigen::Vector3d>& clear_only,
                          const Eigen::Vector3d& origin_e) {
  const octomap::point3d origin(origin_e.x(), origin_e.y(), origin_e.z());
  // The cells of this view: marks_ (zero between inserts) over the dense box, and the
  // unique cells in free_list_ / occupied_list_. End cells outside the box (rays to points
  // beyond the bounds) are told apart by a hash set.
  free_list_.clear();
  occupied_list_.clear();
  std::vector<octomap::OcTreeKey> occupied_outside;  // none: a point in bounds is in the box
  octomap::KeyRay ray;
  markHits(hits, origin, &ray, &occupied_outside);
  markClearOnly(clear_only, origin_e, &ray);
  // The neighbourhood of this view's surface: occupied cells there stay (see surface_guard).
  // Free cells are inside the box: guarded cells outside it do not matter.
  markSurfaceGuard();
  if (applyMarks(occupied_outside)) inner_dirty_ = true;
  std::fill(marks_.begin(), marks_.end(), 0);
}

size_t OccupancyMap::clearBox(const Eigen::Isometry3d& box_pose, const Eigen::Vector3d& size) {
  return setBox(box_pose, size, false);
}

size_t OccupancyMap::fillBox(const Eigen::Isometry3d& box_pose, const Eigen::Vector3d& size) {
  return setBox(box_pose, size, true);
}

size_t OccupancyMap::setBox(const Eigen::Isometry3d& box_pose, const Eigen::Vector3d& size,
                            bool occupied) {
  if (!(size.array() > 0.0).all()) return 0;
  const double r = config_.resolution;
  const Eigen::Vector3d half = size / 2;
  // World AABB of the box.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d c((k & 1 ? 1 : -1) * half.x(), (k & 2 ? 1 : -1) * half.y(),
                            (k & 4 ? 1 : -1) * half.z());
    const Eigen::Vector3d w = box_pose * c;
    lo = lo.cwiseMin(w);
    hi = hi.cwiseMax(w);
  }
  lo = lo.cwiseMax(config_.min);
  hi = hi.cwiseMin(config_.max);
  const Eigen::Isometry3d inv = box_pose.inverse();
  size_t changed = 0;
  for (double x = std::floor(lo.x() / r) * r + r / 2; x < hi.x(); x += r)
    for (double y = std::floor(lo.y() / r) * r + r / 2; y < hi.y(); y += r)
      for (double z = std::floor(lo.z() / r) * r + r / 2; z < hi.z(); z += r) {
        const Eigen::Vector3d q = inv * Eigen::Vector3d(x, y, z);
        if (std::abs(q.x()) > half.x() || std::abs(q.y()) > half.y() || std::abs(q.z()) > half.z())
          continue;
        const octomap::point3d p(x, y, z);
        if (protectedCell(p) || !inBounds(p)) continue;
        if (setCell(p, occupied)) ++changed;
      }
  if (changed) inner_dirty_ = true;
  return changed;
}

bool OccupancyMap::setCell(const octomap::point3d& p, bool occupied) {
  // at the clamping bound the cell is as sure as the map's updates can make it
  const float target = occupied ? tree_->getClampingThresMaxLog() : tree_->getClampingThresMinLog();
  const uint8_t at_bound = occupied ? AT_MAX : AT_MIN;
  octomap::OcTreeKey key;
  size_t i;
  if (!tree_->coordToKeyChecked(p, key)) return true;  // out of the tree's range: counted
  if (indexOf(key, &i)) {
    if (cells_[i] & at_bound) return false;
    octomap::OcTreeNode* n = nodes_[i];
    if (n != nullptr && !tree_->isChangeDetectionEnabled())
      n->setLogOdds(target);  // what setNodeValue does at an existing leaf
    else
      n = tree_->setNodeValue(key, target, true);
    mirror(i, n);
    return true;
  }
  const octomap::OcTreeNode* n = tree_->search(key);
  if (n != nullptr && (occupied ? n->getLogOdds() >= target : n->getLogOdds() <= target))
    return false;
  tree_->setNodeValue(key, target, true);
  return true;
}

OccupancyMap::Cell OccupancyMap::cellAt(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* n = tree_->search(p.x(), p.y(), p.z());
  if (n == nullptr) return UNKNOWN;
  return tree_->isNodeOccupied(n) ? OCCUPIED : FREE;
}

void OccupancyMap::toVoxelGrid(Eigen::Vector3d* origin, std::array<uint32_t, 3>* dims,
                               std::vector<uint8_t>* data) const {
  const double r = config_.resolution;
  *origin = config_.min;
  for (int i = 0; i < 3; ++i)
    (*dims)[i] = static_cast<uint32_t>(std::ceil((config_.max[i] - config_.min[i]) / r - 1e-9));
  const size_t nx = (*dims)[0], ny = (*dims)[1], nz = (*dims)[2];
  if (voxel_copy_) {
    // The dense cells are the leaves (the map never prunes): a copy.
    data->resize(nx * ny * nz);
    const size_t ox = voxel_offset_[0][0];
    for (size_t iz = 0; iz < nz; ++iz)
      for (size_t iy = 0; iy < ny; ++iy) {
        const size_t oy = voxel_offset_[1][iy], oz = voxel_offset_[2][iz];
        const uint8_t* in = &cells_[ox + n_[0] * (oy + n_[1] * oz)];
        uint8_t* out = data->data() + nx * (iy + ny * iz);
        for (size_t ix = 0; ix < nx; ++ix) out[ix] = in[ix] & CELL_MASK;
      }
    return;
  }
  data->assign(nx * ny * nz, UNKNOWN);
  const octomap::point3d bmin(config_.min.x(), config_.min.y(), config_.min.z());
  const octomap::point3d bmax(config_.max.x(), config_.max.y(), config_.max.z());
  for (auto it = tree_->begin_leafs_bbx(bmin, bmax), end = tree_->end_leafs_bbx(); it != end;
       ++it) {
    const uint8_t v = tree_->isNodeOccupied(*it) ? OCCUPIED : FREE;
    const double s = it.getSize();
    const octomap::point3d c = it.getCoordinate();
    // A leaf may span several cells (pruned nodes).
    const long x0 = std::lround((c.x() - s / 2 - origin->x()) / r);
    const long y0 = std::lround((c.y() - s / 2 - origin->y()) / r);
    const long z0 = std::lround((c.z() - s / 2 - origin->z()) / r);
    const long n = std::max(1L, std::lround(s / r));
    for (long iz = std::max(0L, z0); iz < std::min<long>(nz, z0 + n); ++iz)
      for (long iy = std::max(0L, y0); iy < std::min<long>(ny, y0 + n); ++iy)
        for (long ix = std::max(0L, x0); ix < std::min<long>(nx, x0 + n); ++ix)
          (*data)[ix + nx * (iy + ny * iz)] = v;
  }
}

std::string OccupancyMap::binaryData() const {
  std::vector<int8_t> bytes;
  binaryData(&bytes);
  return std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

void OccupancyMap::binaryData(std::vector<int8_t>* out) const {
  // Reads the structure and the leaves, not the inner nodes' values (no flushInner).
  out->clear();
  if (tree_->getRoot() == nullptr) return;
  out->reserve(tree_->size() / 2);
  appendBinary(*tree_, tree_->getRoot(), out);
}

size_t OccupancyMap::occupiedLeafCount() const {
  size_t n = 0;
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it)
    if (tree_->isNodeOccupied(*it)) ++n;
  return n;
}

}  // namespace euroc_vision
