// Test code: the obstacle map as OccupancyMap computed it before its dense per-cell arrays
// (octomap::KeySet for the cells of a view, a tree search per guarded cell, a leaf
// iteration for the dense grid). The gtest and map_bench compare OccupancyMap with it.
#pragma once

#include <octomap/OcTree.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "euroc_vision/occupancy_map.h"

namespace euroc_vision {
namespace reference {

class KeySetMap {
 public:
  explicit KeySetMap(const MapConfig& config) : config_(config) { reset(); }

  void reset() {
    tree_.reset(new octomap::OcTree(config_.resolution));
    tree_->setProbHit(config_.prob_hit);
    tree_->setProbMiss(config_.prob_miss);
    tree_->setClampingThresMin(config_.clamp_min);
    tree_->setClampingThresMax(config_.clamp_max);
    const double r = config_.resolution;
    for (double z = config_.min.z() + r / 2; z < 0.0; z += r)
      for (double x = config_.min.x() + r / 2; x < config_.max.x(); x += r)
        for (double y = config_.min.y() + r / 2; y < config_.max.y(); y += r) {
          const octomap::point3d p(x, y, z);
          if (protectedCell(p))
            tree_->setNodeValue(p, static_cast<float>(tree_->getClampingThresMaxLog()), true);
        }
    tree_->updateInnerOccupancy();
  }

  void insert(const std::vector<Eigen::Vector3d>& hits,
              const std::vector<Eigen::Vector3d>& clear_only, const Eigen::Vector3d& origin_e) {
    const octomap::point3d origin(origin_e.x(), origin_e.y(), origin_e.z());
    octomap::KeySet free_cells, occupied_cells, ends;
    octomap::KeyRay ray;
    auto cast = [&](const octomap::point3d& end) {
      if (!tree_->computeRayKeys(origin, end, ray)) return;
      for (const auto& k : ray)
        if (inBounds(tree_->keyToCoord(k))) free_cells.insert(k);
    };
    for (const auto& h : hits) {
      const octomap::point3d p(h.x(), h.y(), h.z());
      octomap::OcTreeKey key;
      if (!tree_->coordToKeyChecked(p, key) || !ends.insert(key).second) continue;
      if (inBounds(p)) occupied_cells.insert(key);
      cast(p);
    }
    octomap::KeySet clear_ends;
    for (const auto& c : clear_only) {
      const Eigen::Vector3d d = c - origin_e;
      const double len = d.norm();
      if (len <= config_.clear_shortening) continue;
      const Eigen::Vector3d e = origin_e + d * ((len - config_.clear_shortening) / len);
      const octomap::point3d p(e.x(), e.y(), e.z());
      octomap::OcTreeKey key;
      if (!tree_->coordToKeyChecked(p, key) || !clear_ends.insert(key).second) continue;
      cast(p);
      if (inBounds(p)) free_cells.insert(key);
    }
    octomap::KeySet guarded;
    const int g = std::max(0, config_.surface_guard);
    if (g > 0)
      for (const auto& k : occupied_cells)
        for (int dx = -g; dx <= g; ++dx)
          for (int dy = -g; dy <= g; ++dy)
            for (int dz = -g; dz <= g; ++dz)
              guarded.insert(octomap::OcTreeKey(static_cast<octomap::key_type>(k[0] + dx),
                                                static_cast<octomap::key_type>(k[1] + dy),
                                                static_cast<octomap::key_type>(k[2] + dz)));
    for (const auto& k : free_cells) {
      if (occupied_cells.count(k) || protectedCell(tree_->keyToCoord(k))) continue;
      if (guarded.count(k)) {
        const octomap::OcTreeNode* n = tree_->search(k);
        if (n != nullptr && tree_->isNodeOccupied(n)) continue;
      }
      tree_->updateNode(k, false, true);
    }
    for (const auto& k : occupied_cells) tree_->updateNode(k, true, true);
    tree_->updateInnerOccupancy();
  }

  size_t clearBox(const Eigen::Isometry3d& box_pose, const Eigen::Vector3d& size) {
    if (!(size.array() > 0.0).all()) return 0;
    const double r = config_.resolution;
    const Eigen::Vector3d half = size / 2;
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
    const double lmin = tree_->getClampingThresMinLog();
    for (double x = std::floor(lo.x() / r) * r + r / 2; x < hi.x(); x += r)
      for (double y = std::floor(lo.y() / r) * r + r / 2; y < hi.y(); y += r)
        for (double z = std::floor(lo.z() / r) * r + r / 2; z < hi.z(); z += r) {
          const Eigen::Vector3d q = inv * Eigen::Vector3d(x, y, z);
          if (std::abs(q.x()) > half.x() || std::abs(q.y()) > half.y() ||
              std::abs(q.z()) > half.z())
            continue;
          const octomap::point3d p(x, y, z);
          if (protectedCell(p) || !inBounds(p)) continue;
          octomap::OcTreeNode* n = tree_->search(p);
          if (n != nullptr && n->getLogOdds() <= lmin) continue;
          tree_->setNodeValue(p, static_cast<float>(lmin), true);
          ++changed;
        }
    if (changed) tree_->updateInnerOccupancy();
    return changed;
  }

  void toVoxelGrid(Eigen::Vector3d* origin, std::array<uint32_t, 3>* dims,
                   std::vector<uint8_t>* data) const {
    const double r = config_.resolution;
    *origin = config_.min;
    for (int i = 0; i < 3; ++i)
      (*dims)[i] = static_cast<uint32_t>(std::ceil((config_.max[i] - config_.min[i]) / r - 1e-9));
    const size_t nx = (*dims)[0], ny = (*dims)[1], nz = (*dims)[2];
    data->assign(nx * ny * nz, OccupancyMap::UNKNOWN);
    const octomap::point3d bmin(config_.min.x(), config_.min.y(), config_.min.z());
    const octomap::point3d bmax(config_.max.x(), config_.max.y(), config_.max.z());
    for (auto it = tree_->begin_leafs_bbx(bmin, bmax), end = tree_->end_leafs_bbx(); it != end;
         ++it) {
      const uint8_t v = tree_->isNodeOccupied(*it) ? OccupancyMap::OCCUPIED : OccupancyMap::FREE;
      const double s = it.getSize();
      const octomap::point3d c = it.getCoordinate();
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

  std::string binaryData() const {
    std::stringstream ss;
    tree_->writeBinaryData(ss);
    return ss.str();
  }

  OccupancyMap::Cell cellAt(const Eigen::Vector3d& p) const {
    const octomap::OcTreeNode* n = tree_->search(p.x(), p.y(), p.z());
    if (n == nullptr) return OccupancyMap::UNKNOWN;
    return tree_->isNodeOccupied(n) ? OccupancyMap::OCCUPIED : OccupancyMap::FREE;
  }

  const octomap::OcTree& tree() const { return *tree_; }

 private:
  bool inBounds(const octomap::point3d& p) const {
    return p.x() >= config_.min.x() && p.y() >= config_.min.y() && p.z() >= config_.min.z() &&
           p.x() < config_.max.x() && p.y() < config_.max.y() && p.z() < config_.max.z();
  }
  bool protectedCell(const octomap::point3d& c) const {
    return c.z() < 0.0 && std::abs(c.x()) < config_.table_size_x / 2 &&
           std::abs(c.y()) < config_.table_size_y / 2;
  }

  MapConfig config_;
  std::unique_ptr<octomap::OcTree> tree_;
};

}  // namespace reference
}  // namespace euroc_vision
