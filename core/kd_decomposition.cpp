// See kd_decomposition.h. A node with `parts` ranks gives floor(parts / 2) to its lower side
// and the rest to the upper one, and splits where the lower side's weight is closest to that
// share, over every block boundary of the axis where its blocks extend furthest (ties: the
// lower axis, then the lower plane). Empty bricks are allowed (fewer blocks than ranks).
#include "core/kd_decomposition.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace mfrt::core {

KdDecomposition KdDecomposition::build(std::vector<WeightedBlock> blocks, int blockSize, int parts) {
  // A canonical order, so that the input order cannot change a tie.
  std::sort(blocks.begin(), blocks.end(), [](const WeightedBlock& a, const WeightedBlock& b) {
    return std::tie(a.origin.x, a.origin.y, a.origin.z) < std::tie(b.origin.x, b.origin.y, b.origin.z);
  });
  KdDecomposition d;
  d.buildNode(blocks, 0, blocks.size(), std::max(parts, 1), KdBrick{}, blockSize);
  return d;
}

int KdDecomposition::buildNode(std::vector<WeightedBlock>& blocks, std::size_t begin, std::size_t end,
                               int parts, KdBrick cell, int blockSize) {
  const int index = int(m_nodes.size());
  m_nodes.emplace_back();
  IVec3 lo(KdBrick::kUnbounded), hi(-KdBrick::kUnbounded);
  std::uint64_t weight = 0;
  for (std::size_t i = begin; i < end; ++i) {
    lo = glm::min(lo, blocks[i].origin);
    hi = glm::max(hi, blocks[i].origin + IVec3(blockSize));
    weight += blocks[i].weight;
  }
  if (parts == 1 || end - begin < 2) {
    if (parts > 1) {  // fewer blocks than ranks: the rest get empty bricks below
      // Split off empty cells so that there is still one brick per rank: the upper side of
      // a plane past every block.
      const int axis = 0;
      const int plane = (begin < end ? hi[axis] : cell.lower[axis] == -KdBrick::kUnbounded ? 0 : cell.lower[axis]);
      KdBrick left = cell, right = cell;
      left.upper[axis] = plane;
      right.lower[axis] = plane;
      m_nodes[index].axis = axis;
      m_nodes[index].split = plane;
      const int l = buildNode(blocks, begin, end, 1, left, blockSize);
      const int r = buildNode(blocks, end, end, parts - 1, right, blockSize);
      m_nodes[index].left = l;
      m_nodes[index].right = r;
      return index;
    }
    KdBrick b = cell;
    b.weight = weight;
    b.blocks = end - begin;
    if (begin < end) {
      b.blocksLower = lo;
      b.blocksUpper = hi;
    }
    m_nodes[index].brick = int(m_bricks.size());
    m_bricks.push_back(b);
    return index;
  }
  const int leftParts = parts / 2;
  const double target = double(weight) * leftParts / parts;
  // The axis where the blocks extend furthest (ties: the lower axis).
  const IVec3 extent = hi - lo;
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (extent[a] > extent[axis]) axis = a;
  // Weight per block plane along the axis, then the best prefix.
  std::map<int, std::uint64_t> perPlane;
  for (std::size_t i = begin; i < end; ++i) perPlane[blocks[i].origin[axis]] += blocks[i].weight;
  int split = perPlane.rbegin()->first;
  double best = INFINITY;
  std::uint64_t prefix = 0;
  for (auto it = perPlane.begin(); it != perPlane.end(); ++it) {
    if (it != perPlane.begin()) {
      const double miss = std::abs(double(prefix) - target);
      if (miss < best) {
        best = miss;
        split = it->first;
      }
    }
    prefix += it->second;
  }
  const auto mid = std::stable_partition(blocks.begin() + begin, blocks.begin() + end,
                                         [&](const WeightedBlock& b) { return b.origin[axis] < split; });
  const std::size_t m = std::size_t(mid - blocks.begin());
  KdBrick left = cell, right = cell;
  left.upper[axis] = split;
  right.lower[axis] = split;
  m_nodes[index].axis = axis;
  m_nodes[index].split = split;
  const int l = buildNode(blocks, begin, m, leftParts, left, blockSize);
  const int r = buildNode(blocks, m, end, parts - leftParts, right, blockSize);
  m_nodes[index].left = l;
  m_nodes[index].right = r;
  return index;
}

template <class Front>
void KdDecomposition::order(int node, const Front& leftFirst, std::vector<int>& out) const {
  const Node& n = m_nodes[std::size_t(node)];
  if (n.axis < 0) {
    out.push_back(n.brick);
    return;
  }
  const bool l = leftFirst(n.axis, n.split);
  order(l ? n.left : n.right, leftFirst, out);
  order(l ? n.right : n.left, leftFirst, out);
}

std::vector<int> KdDecomposition::orderFromPoint(const DVec3& eye) const {
  std::vector<int> out;
  // The plane between voxels split - 1 and split lies at index coordinate split - 0.5.
  if (!m_nodes.empty())
    order(0, [&](int axis, int split) { return eye[axis] < double(split) - 0.5; }, out);
  return out;
}

std::vector<int> KdDecomposition::orderAlong(const DVec3& direction) const {
  std::vector<int> out;
  if (!m_nodes.empty()) order(0, [&](int axis, int) { return direction[axis] >= 0.0; }, out);
  return out;
}

double KdDecomposition::imbalance() const {
  std::uint64_t total = 0, most = 0;
  for (const KdBrick& b : m_bricks) {
    total += b.weight;
    most = std::max(most, b.weight);
  }
  return total > 0 ? double(most) * double(m_bricks.size()) / double(total) : 1.0;
}

}  // namespace mfrt::core
