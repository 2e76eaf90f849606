// Euclidean clustering on a hash grid (no PCL: pcl::EuclideanClusterExtraction's per-point radius
// searches took ~500 ms on the 50 000 object points of PCL's tabletop scene; this takes ~10 ms).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>
#include <unordered_map>

#include "proxfusion/perception/segmentation.h"

namespace proxfusion::perception {

namespace {

struct DisjointSets {
  explicit DisjointSets(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {
    while (parent[static_cast<size_t>(i)] != i) {
      parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
      i = parent[static_cast<size_t>(i)];
    }
    return i;
  }
  void join(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[static_cast<size_t>(std::max(a, b))] = std::min(a, b);
  }
  std::vector<int> parent;
};

// Open-addressing table from cube key to cube index: the clustering does ~60 lookups per cube,
// which std::unordered_map makes the dominant cost.
class CubeTable {
 public:
  explicit CubeTable(size_t cubes) {
    size_t capacity = 16;
    int bits = 4;
    while (capacity < 2 * cubes) {
      capacity <<= 1;
      ++bits;
    }
    keys_.assign(capacity, kEmpty);
    values_.assign(capacity, -1);
    mask_ = capacity - 1;
    shift_ = 64 - bits;
  }
  void insert(int64_t key, int value) {
    size_t slot = hash(key);
    while (keys_[slot] != kEmpty) slot = (slot + 1) & mask_;
    keys_[slot] = key;
    values_[slot] = value;
  }
  int find(int64_t key) const {
    for (size_t slot = hash(key);; slot = (slot + 1) & mask_) {
      if (keys_[slot] == key) return values_[slot];
      if (keys_[slot] == kEmpty) return -1;
    }
  }

 private:
  static constexpr int64_t kEmpty = -1;  // keys are non-negative
  // Fibonacci hashing: the top bits of the product depend on every bit of the key.
  size_t hash(int64_t key) const {
    return static_cast<size_t>((static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  std::vector<int64_t> keys_;
  std::vector<int> values_;
  size_t mask_ = 0;
  int shift_ = 60;
};

int64_t cell_key(int64_t x, int64_t y, int64_t z) {
  // 21 bits per axis: +-1e6 cells of a few mm, far beyond any cloud.
  return ((x + (1 << 20)) << 42) | ((y + (1 << 20)) << 21) | (z + (1 << 20));
}

}  // namespace

std::vector<std::vector<int>> euclidean_clusters(const Points& points, double radius) {
  std::vector<std::vector<int>> clusters;
  if (points.empty()) return clusters;
  // Any two points of a cube of side radius/sqrt(3) are within radius of each other.
  const double side = radius / std::sqrt(3.0);
  const double inv = 1.0 / side;
  std::vector<Eigen::Vector3i> cell(points.size());
  std::vector<int> order(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    cell[i] = Eigen::Vector3i(static_cast<int>(std::floor(points[i].x() * inv)),
                              static_cast<int>(std::floor(points[i].y() * inv)),
                              static_cast<int>(std::floor(points[i].z() * inv)));
    order[i] = static_cast<int>(i);
  }
  std::vector<int64_t> keys(points.size());
  for (size_t i = 0; i < points.size(); ++i) keys[i] = cell_key(cell[i].x(), cell[i].y(), cell[i].z());
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return keys[static_cast<size_t>(a)] < keys[static_cast<size_t>(b)]; });
  // Cubes: [begin, end) ranges of `order`.
  struct Cube {
    Eigen::Vector3i cell;
    int begin, end;
    Eigen::Vector3f lo, hi;  // bounds of its points
  };
  std::vector<Cube> cubes;
  std::vector<int64_t> cube_keys;
  for (size_t k = 0; k < order.size();) {
    size_t e = k;
    const int64_t key = keys[static_cast<size_t>(order[k])];
    while (e < order.size() && keys[static_cast<size_t>(order[e])] == key) ++e;
    cube_keys.push_back(key);
    Cube cube{cell[static_cast<size_t>(order[k])], static_cast<int>(k), static_cast<int>(e),
              points[static_cast<size_t>(order[k])], points[static_cast<size_t>(order[k])]};
    for (size_t i = k; i < e; ++i) {
      cube.lo = cube.lo.cwiseMin(points[static_cast<size_t>(order[i])]);
      cube.hi = cube.hi.cwiseMax(points[static_cast<size_t>(order[i])]);
    }
    cubes.push_back(cube);
    k = e;
  }
  CubeTable cube_of_key(cubes.size());
  for (size_t c = 0; c < cubes.size(); ++c) cube_of_key.insert(cube_keys[c], static_cast<int>(c));
  // Neighbour offsets whose cubes can hold points within `radius`: the gap between cubes offset
  // by d is side * sqrt(sum(max(|d_i| - 1, 0)^2)); with side = radius / sqrt(3), |d_i| <= 2.
  std::vector<Eigen::Vector3i> offsets;
  for (int dx = -2; dx <= 2; ++dx) {
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dz = -2; dz <= 2; ++dz) {
        const Eigen::Vector3i d(dx, dy, dz);
        if (std::make_tuple(dx, dy, dz) <= std::make_tuple(0, 0, 0)) continue;  // each pair once
        double gap2 = 0;
        for (int a = 0; a < 3; ++a) gap2 += std::pow(std::max(std::abs(d[a]) - 1, 0), 2);
        if (gap2 * side * side <= radius * radius) offsets.push_back(d);
      }
    }
  }
  DisjointSets sets(cubes.size());
  const float r2 = static_cast<float>(radius * radius);
  // Touching cubes first: on a continuous surface they join almost everything, and the far
  // offsets (whose pair checks cost the most) are then skipped as already joined.
  std::stable_sort(offsets.begin(), offsets.end(), [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    return a.cwiseAbs().maxCoeff() < b.cwiseAbs().maxCoeff();
  });
  for (const Eigen::Vector3i& d : offsets) {
    for (size_t c = 0; c < cubes.size(); ++c) {
      const Cube& a = cubes[c];
      const Eigen::Vector3i n = a.cell + d;
      const int other = cube_of_key.find(cell_key(n.x(), n.y(), n.z()));
      if (other < 0) continue;
      if (sets.find(static_cast<int>(c)) == sets.find(other)) continue;
      const Cube& b = cubes[static_cast<size_t>(other)];
      // Points' bounds farther apart than the radius: no pair can be close.
      const Eigen::Vector3f gap = (a.lo - b.hi).cwiseMax(b.lo - a.hi).cwiseMax(0.f);
      if (gap.squaredNorm() > r2) continue;
      bool close = false;
      for (int i = a.begin; i < a.end && !close; ++i) {
        const Eigen::Vector3f& p = points[static_cast<size_t>(order[static_cast<size_t>(i)])];
        for (int j = b.begin; j < b.end; ++j) {
          if ((points[static_cast<size_t>(order[static_cast<size_t>(j)])] - p).squaredNorm() <= r2) {
            close = true;
            break;
          }
        }
      }
      if (close) sets.join(static_cast<int>(c), other);
    }
  }
  std::unordered_map<int, int> cluster_of_root;
  for (size_t c = 0; c < cubes.size(); ++c) {
    const int root = sets.find(static_cast<int>(c));
    auto [it, inserted] = cluster_of_root.emplace(root, static_cast<int>(clusters.size()));
    if (inserted) clusters.emplace_back();
    std::vector<int>& members = clusters[static_cast<size_t>(it->second)];
    for (int i = cubes[c].begin; i < cubes[c].end; ++i) members.push_back(order[static_cast<size_t>(i)]);
  }
  return clusters;
}

}  // namespace proxfusion::perception
