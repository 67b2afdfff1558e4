// map_bench: the obstacle map's update on synthetic views (test/synthetic_views.h), the
// KeySet reference (test/map_reference.h, the algorithm before the dense arrays) against
// OccupancyMap, in one process, no ROS.
//   map_bench [VIEWS [WIDTH HEIGHT [REPEAT [dense]]]]   (defaults: 8 views, 640 480, 1)
// ("dense": OccupancyMap only, e.g. under perf).
// Per view and map: insert, the clearBox of four robot-like boxes, toVoxelGrid and
// binaryData, in thread CPU time (ms) and wall time; then whether both maps ended equal.
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>

#include "euroc_vision/occupancy_map.h"
#include "map_reference.h"
#include "synthetic_views.h"

using namespace euroc_vision;

namespace {

struct Clock {
  double cpu = 0.0, wall = 0.0;  // s
};

double threadCpu() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

void timed(Clock* c, const std::function<void()>& f) {
  const double c0 = threadCpu();
  const auto w0 = std::chrono::steady_clock::now();
  f();
  c->cpu += threadCpu() - c0;
  c->wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
}

enum Phase { INSERT, CLEAR, GRID, BINARY, PHASES };
const char* kPhase[PHASES] = {"insert", "clearBox x4", "toVoxelGrid", "binaryData"};

template <typename Map>
void run(Map* map, const std::vector<synthetic::View>& views, int repeat,
         std::array<Clock, PHASES>* clocks, std::vector<double>* per_view,
         std::vector<uint8_t>* grid, std::string* bytes) {
  const std::vector<synthetic::Box> robot = synthetic::robotBoxes();
  Eigen::Vector3d origin;
  std::array<uint32_t, 3> dims;
  for (int r = 0; r < repeat; ++r)
    for (const auto& v : views) {
      const double before = (*clocks)[INSERT].cpu;
      timed(&(*clocks)[INSERT], [&] { map->insert(v.hits, v.clear_only, v.origin); });
      per_view->push_back((*clocks)[INSERT].cpu - before);
      timed(&(*clocks)[CLEAR], [&] {
        for (const auto& b : robot) map->clearBox(b.pose, b.size);
      });
      timed(&(*clocks)[GRID], [&] { map->toVoxelGrid(&origin, &dims, grid); });
      timed(&(*clocks)[BINARY], [&] { *bytes = map->binaryData(); });
    }
}

}  // namespace

int main(int argc, char** argv) {
  const int n_views = argc > 1 ? std::atoi(argv[1]) : 8;
  const int width = argc > 3 ? std::atoi(argv[2]) : 640;
  const int height = argc > 3 ? std::atoi(argv[3]) : 480;
  const int repeat = argc > 4 ? std::atoi(argv[4]) : 1;
  const bool dense_only = argc > 5 && std::strcmp(argv[5], "dense") == 0;
  std::vector<synthetic::View> views = synthetic::sceneViews(width, height, 1);
  if (n_views < static_cast<int>(views.size())) views.resize(std::max(1, n_views));
  size_t hits = 0, clears = 0;
  for (const auto& v : views) hits += v.hits.size(), clears += v.clear_only.size();
  const double n = static_cast<double>(views.size()) * repeat;
  std::printf("%zu views %dx%d (x%d): %.0f hits, %.0f clear-only points per view\n", views.size(),
              width, height, repeat, hits / static_cast<double>(views.size()),
              clears / static_cast<double>(views.size()));

  const MapConfig cfg;
  std::array<Clock, PHASES> old_c{}, new_c{};
  std::vector<double> old_v, new_v;
  std::vector<uint8_t> old_grid, new_grid;
  std::string old_bytes, new_bytes;
  if (!dense_only) {
    reference::KeySetMap ref(cfg);
    run(&ref, views, repeat, &old_c, &old_v, &old_grid, &old_bytes);
  }
  {
    OccupancyMap map(cfg);
    run(&map, views, repeat, &new_c, &new_v, &new_grid, &new_bytes);
  }
  std::printf("%-14s %12s %12s %8s %12s %12s\n", "ms per view", "KeySet cpu", "dense cpu", "ratio",
              "KeySet wall", "dense wall");
  Clock old_t, new_t;
  for (int p = 0; p < PHASES; ++p) {
    std::printf("%-14s %12.1f %12.1f %8.1f %12.1f %12.1f\n", kPhase[p], 1e3 * old_c[p].cpu / n,
                1e3 * new_c[p].cpu / n, old_c[p].cpu / std::max(1e-12, new_c[p].cpu),
                1e3 * old_c[p].wall / n, 1e3 * new_c[p].wall / n);
    old_t.cpu += old_c[p].cpu, old_t.wall += old_c[p].wall;
    new_t.cpu += new_c[p].cpu, new_t.wall += new_c[p].wall;
  }
  std::printf("%-14s %12.1f %12.1f %8.1f %12.1f %12.1f\n", "total", 1e3 * old_t.cpu / n,
              1e3 * new_t.cpu / n, old_t.cpu / std::max(1e-12, new_t.cpu), 1e3 * old_t.wall / n,
              1e3 * new_t.wall / n);
  std::printf("insert cpu ms, view by view:\n");
  for (size_t i = 0; i < new_v.size(); ++i)
    std::printf("  %2zu  KeySet %7.1f  dense %7.1f\n", i, i < old_v.size() ? 1e3 * old_v[i] : 0.0,
                1e3 * new_v[i]);
  if (dense_only) return 0;
  const bool same = old_grid == new_grid && old_bytes == new_bytes;
  std::printf("same grid and octree bytes: %s\n", same ? "yes" : "NO");
  return same ? 0 : 1;
}
