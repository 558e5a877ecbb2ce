#include "curb/dds/road_cache.hpp"

#include <algorithm>
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

namespace curb::dds {

namespace {

// The road's CDR bytes (little endian, as on the wire), into `out`.
void KeyOf(const msgs::wire::RoadGeometry& road, std::string* out) {
  out->assign(msgs::wire::RoadGeometry::getCdrSerializedSize(road), '\0');
  eprosima::fastcdr::FastBuffer buffer(out->data(), out->size());
  eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);
  road.serialize(cdr);
  out->resize(cdr.getSerializedDataLength());
}

}  // namespace

RoadModelCache::RoadModelCache(std::size_t capacity) : capacity_(std::max<std::size_t>(1, capacity)) {}

Result<std::shared_ptr<const RoadModel>> RoadModelCache::Get(const msgs::wire::RoadGeometry& wire_road,
                                                            const RoadGeometry& geometry) {
  KeyOf(wire_road, &scratch_);
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (entries_[i].key == scratch_) {
      ++hits_;
      std::rotate(entries_.begin(), entries_.begin() + static_cast<std::ptrdiff_t>(i),
                  entries_.begin() + static_cast<std::ptrdiff_t>(i) + 1);
      return entries_.front().model;
    }
  }
  ++misses_;
  CURB_ASSIGN_OR_RETURN(RoadModel built, RoadModel::Create(geometry));
  auto model = std::make_shared<const RoadModel>(std::move(built));
  if (entries_.size() >= capacity_) entries_.pop_back();
  entries_.insert(entries_.begin(), Entry{scratch_, model});
  return model;
}

}  // namespace curb::dds
