#include "curb/learning/demo_store.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "curb/model/learned_oracle.hpp"

namespace curb::learning {
namespace {

// A random slice 1..slices-1 of a demonstration's future (slices >= 2; t_0 is the expert's
// own state, the same for every candidate).
int RandomFutureSlice(int slices, std::uniform_real_distribution<double>& unit, std::mt19937_64& rng) {
  return 1 + static_cast<int>(unit(rng) * (slices - 1)) % (slices - 1);
}

// One of the logged others of demonstration `di` at slice `k` within 25 m along and 7 m
// across the expert there, drawn uniformly; nullptr (and no draw) when there is none.
const FrenetAgentState* RandomOtherNearExpert(const DemoStore& store, std::size_t di, int k,
                                              std::uniform_real_distribution<double>& unit,
                                              std::mt19937_64& rng) {
  const FrenetAgentState& ex = store.expert[di][static_cast<std::size_t>(k)];
  std::vector<const FrenetAgentState*> near;
  for (const auto& o : store.others[di][static_cast<std::size_t>(k)]) {
    if (std::abs(o.s_m - ex.s_m) < 25.0 && std::abs(o.d_m - ex.d_m) < 7.0) near.push_back(&o);
  }
  if (near.empty()) return nullptr;
  return near[static_cast<std::size_t>(unit(rng) * near.size()) % near.size()];
}

}  // namespace

std::vector<std::string> DemoStore::WindowNames() const {
  std::vector<std::string> names;
  for (const auto& r : recordings) names.push_back(r.window_name);
  return names;
}

std::vector<int> DemoStore::DemosOfWindows(const std::vector<std::string>& windows) const {
  const std::set<std::string> w(windows.begin(), windows.end());
  std::vector<int> out;
  for (std::size_t i = 0; i < demos.size(); ++i) {
    if (w.count(demos[i].window_name)) out.push_back(static_cast<int>(i));
  }
  return out;
}

Result<DemoStore> LoadDemoStore(const std::vector<std::string>& paths, const DemonstrationConfig& demo_config,
                                const grid::GridConfig& grid_config) {
  DemoStore store;
  std::set<std::string> names;
  for (const auto& path : paths) {
    CURB_ASSIGN_OR_RETURN(Recording rec, LoadRecording(path));
    if (!names.insert(rec.window_name).second) {
      return InvalidArgumentError(path + ": window name '" + rec.window_name + "' given twice");
    }
    store.recordings.push_back(std::move(rec));
    store.data_paths.push_back(path);
  }
  for (std::size_t r = 0; r < store.recordings.size(); ++r) {
    const Recording& rec = store.recordings[r];
    for (Demonstration& demo : BuildDemonstrations(rec, demo_config)) {
      auto expert = grid::EgoAtSlices(demo.scene.ego, demo.expert, rec.road, grid_config);
      if (!expert.ok()) {
        ++store.dropped;
        continue;
      }
      store.expert.push_back(std::move(*expert));
      store.others.push_back(grid::OthersAtSlices(demo.scene, rec.road, grid_config));
      store.ego_now.push_back(ToFrenet(demo.scene.ego, rec.road));
      store.recording_index.push_back(static_cast<int>(r));
      store.demos.push_back(std::move(demo));
    }
  }
  if (store.demos.empty()) return InvalidArgumentError("no demonstrations in the given files");
  return store;
}

std::vector<LabelledPair> ExpertPairs(const DemoStore& store, std::span<const int> demos) {
  std::vector<LabelledPair> pairs;
  for (int d : demos) {
    const auto& ex = store.expert[static_cast<std::size_t>(d)];
    for (std::size_t k = 0; k < ex.size(); ++k) {
      LabelledPair p;
      p.demo = d;
      p.slice = static_cast<int>(k);
      p.ego = ex[k];
      p.free = true;
      p.source = PairSource::kExpert;
      pairs.push_back(p);
    }
  }
  return pairs;
}

Status EncodePairs(const DemoStore& store, const grid::GridEncoder& encoder, std::span<const LabelledPair> pairs,
                   float* out) {
  const std::size_t per = encoder.floats_per_grid();
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const LabelledPair& p = pairs[i];
    const auto d = static_cast<std::size_t>(p.demo);
    CURB_RETURN_IF_ERROR(
        encoder.Encode(p.ego, store.others[d][static_cast<std::size_t>(p.slice)], store.road(d), out + i * per));
  }
  return Status::Ok();
}

Status EncodeDenseSamples(const DemoStore& store, const grid::GridEncoder& encoder,
                          std::span<const LabelledPair> pairs, float* inputs, std::vector<int>& cells) {
  const std::size_t per = static_cast<std::size_t>(grid::kNumStateChannels) * encoder.floats_per_channel();
  const GridSpec& spec = encoder.config().spec;
  cells.assign(pairs.size(), -1);
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const LabelledPair& p = pairs[i];
    const auto d = static_cast<std::size_t>(p.demo);
    const FrenetAgentState centre =
        model::MaskCentreAt(store.ego_now[d], p.slice * encoder.config().slice_dt_s);
    CURB_RETURN_IF_ERROR(model::EncodeDenseInput(encoder, centre, store.others[d][static_cast<std::size_t>(p.slice)],
                                                 store.road(d), inputs + i * per));
    if (const auto cell = model::MaskCellOf(spec, centre, p.ego.s_m, p.ego.d_m)) {
      cells[i] = cell->first * spec.cols + cell->second;
    }
  }
  return Status::Ok();
}

std::vector<LabelledPair> ObviousConstrainedPairs(const DemoStore& store, std::span<const int> demos, int per_demo,
                                                  std::mt19937_64& rng) {
  std::vector<LabelledPair> out;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int d : demos) {
    const auto di = static_cast<std::size_t>(d);
    const int slices = static_cast<int>(store.expert[di].size());
    if (slices < 2) continue;
    const RoadModel& road = store.road(di);
    for (int j = 0; j < per_demo; ++j) {
      const int k = RandomFutureSlice(slices, unit, rng);
      const FrenetAgentState& ex = store.expert[di][static_cast<std::size_t>(k)];
      LabelledPair p;
      p.demo = d;
      p.slice = k;
      p.ego = ex;
      p.free = false;
      p.source = PairSource::kObvious;
      bool placed = false;
      if (j % 2 == 0) {
        if (const FrenetAgentState* o = RandomOtherNearExpert(store, di, k, unit, rng)) {
          p.ego.s_m = o->s_m + (unit(rng) - 0.5) * 0.8 * o->length_m;
          p.ego.d_m = o->d_m + (unit(rng) - 0.5) * 0.8 * o->width_m;
          placed = true;
        }
      }
      if (!placed) {
        // A corner of the footprint 0.3-3.3 m beyond the edge (the centre may still be inside).
        const double beyond = 0.3 + 3.0 * unit(rng) - 0.5 * ex.width_m;
        p.ego.d_m = unit(rng) < 0.5 ? road.LeftEdgeD(ex.s_m) + beyond : road.RightEdgeD(ex.s_m) - beyond;
      }
      out.push_back(p);
    }
  }
  return out;
}

std::vector<LabelledPair> ContactConstrainedPairs(const DemoStore& store, std::span<const int> demos, int per_demo,
                                                  double min_overlap_m, double max_overlap_m,
                                                  std::mt19937_64& rng) {
  std::vector<LabelledPair> out;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int d : demos) {
    const auto di = static_cast<std::size_t>(d);
    const int slices = static_cast<int>(store.expert[di].size());
    if (slices < 2) continue;
    for (int j = 0; j < per_demo; ++j) {
      const int k = RandomFutureSlice(slices, unit, rng);
      const FrenetAgentState& ex = store.expert[di][static_cast<std::size_t>(k)];
      const FrenetAgentState* near = RandomOtherNearExpert(store, di, k, unit, rng);
      if (near == nullptr) continue;
      const FrenetAgentState& o = *near;
      const int side = static_cast<int>(unit(rng) * 4.0) % 4;  // behind, in front, right, left of o
      const double overlap = min_overlap_m + (max_overlap_m - min_overlap_m) * unit(rng);
      const double along = unit(rng) - 0.5;
      LabelledPair p;
      p.demo = d;
      p.slice = k;
      p.ego = ex;
      p.free = false;
      p.source = PairSource::kObvious;
      if (side < 2) {
        const double reach = 0.5 * (o.length_m + ex.length_m) - overlap;
        p.ego.s_m = side == 0 ? o.s_m - reach : o.s_m + reach;
        p.ego.d_m = o.d_m + along * 0.8 * o.width_m;
      } else {
        const double reach = 0.5 * (o.width_m + ex.width_m) - overlap;
        p.ego.d_m = side == 2 ? o.d_m - reach : o.d_m + reach;
        p.ego.s_m = o.s_m + along * 0.8 * o.length_m;
      }
      out.push_back(p);
    }
  }
  return out;
}

bool TooCloseOthers(const DemoStore& store, int demo, int slice, double gap_m,
                    std::vector<FrenetAgentState>& out_others) {
  const auto di = static_cast<std::size_t>(demo);
  const auto& others = store.others[di][static_cast<std::size_t>(slice)];
  const FrenetAgentState& ego = store.expert[di][static_cast<std::size_t>(slice)];
  if (others.empty()) return false;
  std::size_t nearest = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < others.size(); ++i) {
    const double dist = std::hypot(others[i].s_m - ego.s_m, others[i].d_m - ego.d_m);
    if (dist < best) {
      best = dist;
      nearest = i;
    }
  }
  out_others = others;
  FrenetAgentState& o = out_others[nearest];
  o.s_m = ego.s_m + 0.5 * ego.length_m + gap_m + 0.5 * o.length_m;
  o.d_m = ego.d_m;
  o.heading_rad = 0.0;
  return true;
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

}  // namespace curb::learning
