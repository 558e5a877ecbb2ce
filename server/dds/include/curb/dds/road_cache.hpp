// curbd builds a road model (Frenet frame, resampled markings and edges) for every scene it
// serves; planners send the same road with every request. RoadModelCache keeps the models of the
// last few roads so that a repeated road is not rebuilt: the key is the road's exact CDR bytes
// (every field, bit for bit), so a hit returns what RoadModel::Create would build.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/road/road_model.hpp"

namespace curb::dds {

/// Least-recently-used cache of road models. Not thread-safe: one per thread.
class RoadModelCache {
 public:
  /// Keeps at most `capacity` (>= 1) roads.
  explicit RoadModelCache(std::size_t capacity = 4);

  /// The model of `geometry`, which must be the domain form of `wire_road` (FromWire of it).
  /// Built with RoadModel::Create on a miss; its errors are returned and not cached.
  Result<std::shared_ptr<const RoadModel>> Get(const msgs::wire::RoadGeometry& wire_road, const RoadGeometry& geometry);

  std::uint64_t hits() const { return hits_; }
  std::uint64_t misses() const { return misses_; }

 private:
  struct Entry {
    std::string key;  // CDR bytes of the wire road
    std::shared_ptr<const RoadModel> model;
  };
  std::size_t capacity_;
  std::vector<Entry> entries_;  // most recently used first
  std::string scratch_;
  std::uint64_t hits_ = 0, misses_ = 0;
};

}  // namespace curb::dds
