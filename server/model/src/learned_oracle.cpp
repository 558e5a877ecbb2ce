#include "curb/model/learned_oracle.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <utility>

#include "curb/model/networks.hpp"
#include "curb/road/frenet_scene.hpp"

namespace curb::model {
namespace {

constexpr double kTimeEps = 1e-6;

// The ego at one slice time of one trajectory.
struct SlicePose {
  int trajectory = 0;
  int slice = 0;
  int point_index = 0;  // first trajectory point at or after t_k
  FrenetAgentState ego;
};

bool Finite(const TrajectoryPoint& p) {
  return std::isfinite(p.t_s) && std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad) &&
         std::isfinite(p.speed_mps);
}

// Interpolates `tr` at the slice times it covers. Returns kNone, or the reason it cannot be
// evaluated (kInvalidInput: malformed; kOutsideGrid: covers no slice time).
ViolationReason SlicesOf(const AgentState& ego, const Trajectory& tr, const RoadModel& road,
                         const grid::GridConfig& cfg, int index, std::vector<SlicePose>& out) {
  const auto& pts = tr.points;
  if (pts.empty()) return ViolationReason::kInvalidInput;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!Finite(pts[i])) return ViolationReason::kInvalidInput;
    if (i > 0 && !(pts[i].t_s > pts[i - 1].t_s)) return ViolationReason::kInvalidInput;
  }
  const std::size_t before = out.size();
  std::size_t seg = 0;
  for (int k = 0; k < cfg.num_slices; ++k) {
    const double t = k * cfg.slice_dt_s;
    if (t < pts.front().t_s - kTimeEps || t > pts.back().t_s + kTimeEps) continue;
    while (seg + 1 < pts.size() && pts[seg + 1].t_s < t - kTimeEps) ++seg;
    const TrajectoryPoint& a = pts[seg];
    const TrajectoryPoint& b = seg + 1 < pts.size() ? pts[seg + 1] : pts[seg];
    const double span = b.t_s - a.t_s;
    const double alpha = span > 0.0 ? std::clamp((t - a.t_s) / span, 0.0, 1.0) : 0.0;
    AgentState s = ego;
    s.future.points.clear();
    s.center_m = Vec2(a.x_m + alpha * (b.x_m - a.x_m), a.y_m + alpha * (b.y_m - a.y_m));
    s.yaw_rad = WrapAngle(a.yaw_rad + alpha * WrapAngle(b.yaw_rad - a.yaw_rad));
    const double speed = a.speed_mps + alpha * (b.speed_mps - a.speed_mps);
    s.velocity_mps = Vec2(std::cos(s.yaw_rad), std::sin(s.yaw_rad)) * speed;
    std::size_t first_at = seg;
    while (first_at < pts.size() && pts[first_at].t_s < t - kTimeEps) ++first_at;
    SlicePose sp;
    sp.trajectory = index;
    sp.slice = k;
    sp.point_index = static_cast<int>(std::min(first_at, pts.size() - 1));
    sp.ego = ToFrenet(s, road);
    out.push_back(sp);
  }
  return out.size() == before ? ViolationReason::kOutsideGrid : ViolationReason::kNone;
}

class LearnedOracle final : public ConstraintOracle {
 public:
  LearnedOracle(std::shared_ptr<LearnedModel> model, grid::GridEncoder encoder, LearnedVariant variant,
                LearnedOracleOptions options)
      : model_(std::move(model)), encoder_(std::move(encoder)), variant_(variant), options_(options) {}

  std::string name() const override { return BackendName(variant_); }

  Result<std::vector<TrajectoryVerdict>> Check(const Scene& scene, const RoadModel& road,
                                              const std::vector<Trajectory>& trajectories,
                                              const CheckOptions& options) override {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      return CheckLocked(scene, road, trajectories, options);
    } catch (const c10::Error& e) {
      return InternalError(std::string("learned oracle: torch error: ") + e.what_without_backtrace());
    }
  }

  Result<DrivableMask> DrivableArea(const Scene& scene, const RoadModel& road) override {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      return DrivableAreaLocked(scene, road);
    } catch (const c10::Error& e) {
      return InternalError(std::string("learned oracle: torch error: ") + e.what_without_backtrace());
    }
  }

 private:
  const grid::GridConfig& cfg() const { return encoder_.config(); }
  int rows() const { return cfg().spec.rows; }
  int cols() const { return cfg().spec.cols; }
  // The dense network of the variant's Check and of every variant's DrivableArea: the
  // distilled student for "learned_distilled", else the dense model.
  DenseNet& MapNet() const { return variant_ == LearnedVariant::kDistilled ? model_->distilled : model_->dense; }
  // The strict threshold of MapNet()'s logits (the masks' 50 % level).
  double MapThreshold() const {
    return variant_ == LearnedVariant::kDistilled ? model_->metadata.distilled_free_logit_threshold
                                                  : model_->metadata.dense_free_logit_threshold;
  }
  // The free-logit threshold a check compares against: the strict one, or the model's
  // fallback threshold when the check is relaxed.
  double Threshold(const CheckOptions& options) const {
    const ModelMetadata& md = model_->metadata;
    return options.relaxed ? FallbackFreeLogitThreshold(md, variant_) : FreeLogitThreshold(md, variant_);
  }

  Result<std::vector<TrajectoryVerdict>> CheckLocked(const Scene& scene, const RoadModel& road,
                                                    const std::vector<Trajectory>& trajectories,
                                                    const CheckOptions& options) {
    std::vector<TrajectoryVerdict> verdicts(trajectories.size());
    std::vector<SlicePose> poses;
    for (std::size_t i = 0; i < trajectories.size(); ++i) {
      const ViolationReason r = SlicesOf(scene.ego, trajectories[i], road, cfg(), static_cast<int>(i), poses);
      if (r != ViolationReason::kNone) {
        verdicts[i].is_valid = false;
        verdicts[i].reason = r;
        verdicts[i].first_violation_index = 0;
        verdicts[i].first_violation_time_s = trajectories[i].points.empty() ? 0.0 : trajectories[i].points[0].t_s;
        verdicts[i].margin = 0.0;
      }
    }
    if (poses.empty()) return verdicts;
    const auto others = grid::OthersAtSlices(scene, road, cfg());
    std::vector<double> logits(poses.size(), std::numeric_limits<double>::quiet_NaN());
    if (variant_ == LearnedVariant::kG) {
      CURB_RETURN_IF_ERROR(PairLogits(poses, others, road, verdicts, options, logits));
    } else {
      CURB_RETURN_IF_ERROR(DenseLogits(scene, poses, others, road, trajectories.size(), options, logits));
    }
    // Poses are grouped by trajectory and ordered by slice.
    const double threshold = Threshold(options);
    std::vector<double> margin(trajectories.size(), std::numeric_limits<double>::infinity());
    for (std::size_t p = 0; p < poses.size(); ++p) {
      const SlicePose& sp = poses[p];
      TrajectoryVerdict& v = verdicts[static_cast<std::size_t>(sp.trajectory)];
      const double logit = logits[p];
      if (std::isnan(logit)) continue;  // not evaluated: an earlier slice already failed
      const bool outside = std::isinf(logit) && logit < 0;
      if (!outside) margin[static_cast<std::size_t>(sp.trajectory)] = std::min(margin[sp.trajectory], logit);
      if (v.is_valid && (outside || logit < threshold)) {
        v.is_valid = false;
        v.reason = outside ? ViolationReason::kOutsideGrid : ViolationReason::kLearnedConstraint;
        v.first_violation_index = sp.point_index;
        v.first_violation_time_s = trajectories[sp.trajectory].points[sp.point_index].t_s;
      }
    }
    for (std::size_t i = 0; i < verdicts.size(); ++i) {
      if (verdicts[i].reason == ViolationReason::kInvalidInput) continue;
      if (std::isfinite(margin[i])) verdicts[i].margin = margin[i] - threshold;
    }
    return verdicts;
  }

  // g on every pose, slice by slice; with stop_at_first_violation, trajectories that already
  // failed at an earlier slice are not evaluated further (their logits stay NaN).
  Status PairLogits(const std::vector<SlicePose>& poses, const std::vector<std::vector<FrenetAgentState>>& others,
                    const RoadModel& road, const std::vector<TrajectoryVerdict>& verdicts, const CheckOptions& options,
                    std::vector<double>& logits) {
    torch::InferenceMode guard;
    const std::size_t per_grid = encoder_.floats_per_grid();
    const double threshold = Threshold(options);
    std::vector<char> failed(verdicts.size(), 0);
    std::vector<std::vector<std::size_t>> by_slice(static_cast<std::size_t>(cfg().num_slices));
    for (std::size_t p = 0; p < poses.size(); ++p) by_slice[static_cast<std::size_t>(poses[p].slice)].push_back(p);
    std::vector<float> buffer;
    for (const auto& level : by_slice) {
      std::vector<std::size_t> todo;
      for (std::size_t p : level) {
        if (!(options.stop_at_first_violation && failed[static_cast<std::size_t>(poses[p].trajectory)])) todo.push_back(p);
      }
      // The poses g runs on (`distinct`) and, for each pose of `todo`, the one whose logit it takes.
      std::vector<std::size_t> distinct;
      std::vector<std::size_t> source(todo.size());
      for (std::size_t j = 0; j < todo.size(); ++j) {
        std::size_t found = distinct.size();
        if (options_.deduplicate_poses) {
          for (std::size_t u = 0; u < distinct.size(); ++u) {
            if (SameBits(poses[distinct[u]].ego, poses[todo[j]].ego)) {
              found = u;
              break;
            }
          }
        }
        if (found == distinct.size()) distinct.push_back(todo[j]);
        source[j] = distinct[found];
      }
      for (std::size_t start = 0; start < distinct.size(); start += static_cast<std::size_t>(options_.batch_size)) {
        const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(options_.batch_size), distinct.size() - start);
        buffer.resize(n * per_grid);
        for (std::size_t j = 0; j < n; ++j) {
          const SlicePose& sp = poses[distinct[start + j]];
          CURB_RETURN_IF_ERROR(encoder_.Encode(sp.ego, others[static_cast<std::size_t>(sp.slice)], road,
                                               buffer.data() + j * per_grid));
        }
        const torch::Tensor x =
            torch::from_blob(buffer.data(), {static_cast<long>(n), grid::kNumChannels, rows(), cols()});
        const torch::Tensor out = model_->constraint->FreeLogit(x).contiguous();
        const float* o = out.data_ptr<float>();
        for (std::size_t j = 0; j < n; ++j) logits[distinct[start + j]] = o[j];
      }
      for (std::size_t j = 0; j < todo.size(); ++j) {
        const double logit = logits[source[j]];
        logits[todo[j]] = logit;
        if (logit < threshold) failed[static_cast<std::size_t>(poses[todo[j]].trajectory)] = 1;
      }
    }
    return Status::Ok();
  }

  // True when the two states are the same bits (the encoder's input, so the same grid).
  static bool SameBits(const FrenetAgentState& a, const FrenetAgentState& b) {
    const auto same = [](double x, double y) { return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y); };
    return a.id == b.id && same(a.s_m, b.s_m) && same(a.d_m, b.d_m) && same(a.heading_rad, b.heading_rad) &&
           same(a.vs_mps, b.vs_mps) && same(a.vd_mps, b.vd_mps) && same(a.length_m, b.length_m) &&
           same(a.width_m, b.width_m);
  }

  // The dense model on every pose: one batched forward pass over the slices the poses need
  // (slices whose poses all belong to trajectories already outside an earlier slice's map
  // are skipped under stop_at_first_violation), then per pose the head at its cell,
  // interpolated at its (vs, vd). Poses outside their slice's map get -inf; with
  // stop_at_first_violation, poses after a trajectory's first violation stay NaN.
  Status DenseLogits(const Scene& scene, const std::vector<SlicePose>& poses,
                     const std::vector<std::vector<FrenetAgentState>>& others, const RoadModel& road,
                     std::size_t num_trajectories, const CheckOptions& options, std::vector<double>& logits) {
    torch::InferenceMode guard;
    const FrenetAgentState ego_now = ToFrenet(scene.ego, road);
    const double threshold = Threshold(options);
    const auto num_slices = static_cast<std::size_t>(cfg().num_slices);
    std::vector<FrenetAgentState> centres;
    for (std::size_t k = 0; k < num_slices; ++k) centres.push_back(MaskCentreAt(ego_now, k * cfg().slice_dt_s));
    std::vector<char> outside_before(num_trajectories, 0);
    std::vector<long> map_of_slice(num_slices, -1);
    std::vector<std::size_t> slices;  // slice of each map
    std::vector<std::size_t> query_pose;
    std::vector<long> query_map, query_cell;
    std::vector<float> query_row, query_col;
    std::vector<double> query_vs, query_vd;
    for (std::size_t p = 0; p < poses.size(); ++p) {  // grouped by trajectory, ordered by slice
      const SlicePose& sp = poses[p];
      const auto t = static_cast<std::size_t>(sp.trajectory);
      if (options.stop_at_first_violation && outside_before[t]) continue;
      const auto slice = static_cast<std::size_t>(sp.slice);
      const auto point = MaskPointOf(cfg().spec, centres[slice], sp.ego.s_m, sp.ego.d_m);
      if (!point) {
        logits[p] = -std::numeric_limits<double>::infinity();
        outside_before[t] = 1;
        continue;
      }
      const std::pair<int, int> cell(static_cast<int>(std::floor(point->first)),
                                     static_cast<int>(std::floor(point->second)));
      if (map_of_slice[slice] < 0) {
        map_of_slice[slice] = static_cast<long>(slices.size());
        slices.push_back(slice);
      }
      query_pose.push_back(p);
      query_map.push_back(map_of_slice[slice]);
      query_cell.push_back(static_cast<long>(cell.first * cols() + cell.second));
      query_row.push_back(static_cast<float>(point->first));
      query_col.push_back(static_cast<float>(point->second));
      query_vs.push_back(sp.ego.vs_mps);
      query_vd.push_back(sp.ego.vd_mps);
    }
    if (!query_pose.empty()) {
      const std::size_t per_input = static_cast<std::size_t>(grid::kNumStateChannels) * encoder_.floats_per_channel();
      std::vector<float> buffer(slices.size() * per_input);
      for (std::size_t m = 0; m < slices.size(); ++m) {
        CURB_RETURN_IF_ERROR(EncodeDenseInput(encoder_, centres[slices[m]], others[slices[m]], road,
                                              buffer.data() + m * per_input));
      }
      const bool same_features = MemoizedFeatures(std::move(buffer), static_cast<long>(slices.size()));
      if (!(same_features && memo_.has_head && memo_.query_map == query_map && memo_.query_cell == query_cell &&
            SameBits(memo_.query_row, query_row) && SameBits(memo_.query_col, query_col) &&
            SameBits(memo_.query_vs, query_vs) && SameBits(memo_.query_vd, query_vd))) {
        DenseNet& net = MapNet();
        const torch::Tensor map = torch::tensor(query_map, torch::kLong);
        const DenseBinTensors bins = DenseBinTensorsAt(net->arch(), query_vs, query_vd);
        const torch::Tensor out =
            (net->arch().bilinear_position
                 ? net->LogitsAtPoints(memo_.features, map, torch::tensor(query_row), torch::tensor(query_col), bins)
                 : net->LogitsAtCells(memo_.features, map, torch::tensor(query_cell, torch::kLong), bins))
                .contiguous();
        const float* o = out.data_ptr<float>();
        memo_.head.assign(o, o + query_pose.size());
        memo_.query_map = std::move(query_map);
        memo_.query_cell = std::move(query_cell);
        memo_.query_row = std::move(query_row);
        memo_.query_col = std::move(query_col);
        memo_.query_vs = std::move(query_vs);
        memo_.query_vd = std::move(query_vd);
        memo_.has_head = true;
      }
      for (std::size_t q = 0; q < query_pose.size(); ++q) logits[query_pose[q]] = memo_.head[q];
    }
    if (options.stop_at_first_violation) {
      std::vector<char> failed(num_trajectories, 0);
      for (std::size_t p = 0; p < poses.size(); ++p) {
        const auto t = static_cast<std::size_t>(poses[p].trajectory);
        if (failed[t]) {
          logits[p] = std::numeric_limits<double>::quiet_NaN();
        } else if (!(logits[p] >= threshold)) {
          failed[t] = 1;
        }
      }
    }
    return Status::Ok();
  }

  Result<DrivableMask> DrivableAreaLocked(const Scene& scene, const RoadModel& road) {
    torch::InferenceMode guard;
    const FrenetAgentState ego_now = ToFrenet(scene.ego, road);
    if (!std::isfinite(ego_now.s_m) || !std::isfinite(ego_now.d_m) || !std::isfinite(ego_now.vs_mps) ||
        !std::isfinite(ego_now.vd_mps)) {
      return InvalidArgumentError("learned oracle: the scene's ego state is not finite");
    }
    const auto others = grid::OthersAtSlices(scene, road, cfg());
    const int n = cfg().num_slices;
    const std::size_t plane = encoder_.floats_per_channel();
    const std::size_t per_input = static_cast<std::size_t>(grid::kNumStateChannels) * plane;
    std::vector<float> buffer(static_cast<std::size_t>(n) * per_input);
    std::vector<FrenetAgentState> centres;
    for (int k = 0; k < n; ++k) {
      centres.push_back(MaskCentreAt(ego_now, k * cfg().slice_dt_s));
      CURB_RETURN_IF_ERROR(EncodeDenseInput(encoder_, centres.back(), others[static_cast<std::size_t>(k)], road,
                                            buffer.data() + static_cast<std::size_t>(k) * per_input));
    }
    MemoizedFeatures(std::move(buffer), n);
    DenseNet& net = MapNet();
    const torch::Tensor logit = net->MapsAt(memo_.features, ego_now.vs_mps, ego_now.vd_mps);
    const torch::Tensor prob = torch::sigmoid(logit - MapThreshold())
                                   .mul(255.0)
                                   .round()
                                   .to(torch::kUInt8)
                                   .contiguous();
    DrivableMask mask;
    mask.stamp_s = scene.stamp_s;
    mask.frame_id = scene.frame_id;
    mask.spec = cfg().spec;
    const std::uint8_t* pr = prob.data_ptr<std::uint8_t>();
    for (int k = 0; k < n; ++k) {
      MaskSlice s;
      s.t_s = k * cfg().slice_dt_s;
      const Vec2 xy = road.reference().ToCartesian({centres[k].s_m, centres[k].d_m});
      s.origin = {xy.x(), xy.y(), road.reference().HeadingAt(centres[k].s_m)};
      s.free_probability.assign(pr + static_cast<std::size_t>(k) * plane, pr + static_cast<std::size_t>(k + 1) * plane);
      mask.slices.push_back(std::move(s));
    }
    std::vector<float> pair(encoder_.floats_per_grid());
    CURB_RETURN_IF_ERROR(encoder_.Encode(ego_now, others[0], road, pair.data()));
    const torch::Tensor px = torch::from_blob(pair.data(), {1, grid::kNumChannels, rows(), cols()});
    mask.ood_score = OodScore(model_->density, px).item<double>();
    mask.out_of_distribution = mask.ood_score > model_->metadata.ood_threshold;
    return mask;
  }

  template <typename T>
  static bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
  }

  // MapNet()'s features of `n` encoded dense inputs in `buffer`, into memo_.features: computed,
  // unless the last forward pass had bit-identical inputs (then kept; returns true). Inference
  // is deterministic, so a kept result is the one a new pass would give. A computed pass keeps
  // `buffer` as its input (moved, not copied); the features do not alias it.
  bool MemoizedFeatures(std::vector<float>&& buffer, long n) {
    if (memo_.features.defined() && SameBits(memo_.input, buffer)) return true;
    memo_.has_head = false;
    memo_.features = torch::Tensor();
    memo_.input.clear();
    const torch::Tensor x = torch::from_blob(buffer.data(), {n, grid::kNumStateChannels, rows(), cols()});
    memo_.features = MapNet()->Features(x);
    memo_.input = std::move(buffer);
    return false;
  }

  // The last forward pass of MapNet() (features of its encoded inputs, and the head at the last
  // check's queries). The planner's relaxed fallback checks the same candidates of the same
  // scene a second time with a lower threshold (in-process, or as a second request to curbd):
  // that check reuses it instead of running the network again. Exact by construction: reused
  // only for bit-identical inputs and queries.
  struct ForwardMemo {
    std::vector<float> input;
    torch::Tensor features;
    bool has_head = false;
    std::vector<long> query_map, query_cell;
    std::vector<float> query_row, query_col;
    std::vector<double> query_vs, query_vd;
    std::vector<float> head;
  };

  std::shared_ptr<LearnedModel> model_;
  grid::GridEncoder encoder_;
  LearnedVariant variant_;
  LearnedOracleOptions options_;
  ForwardMemo memo_;  // guarded by mutex_
  std::mutex mutex_;
};

}  // namespace

const std::vector<std::string>& PairChannelNames() {
  static const std::vector<std::string> names = {"others_occupancy", "others_vs",      "others_vd", "lane_markings",
                                                 "ego_occupancy",    "ego_vs",         "ego_vd"};
  return names;
}

ExpectedInputs ExpectedInputsFor(const grid::GridConfig& grid) {
  ExpectedInputs e;
  e.grid = grid.spec;
  e.channels = PairChannelNames();
  e.normalisation = {{"vs_scale_mps", grid.vs_scale_mps},
                     {"vd_scale_mps", grid.vd_scale_mps},
                     {"road_edge_value", grid.road_edge_value},
                     {"divider_value", grid.divider_value},
                     {"max_extrapolation_s", grid.max_extrapolation_s}};
  e.horizon_s = (grid.num_slices - 1) * grid.slice_dt_s;
  e.slice_dt_s = grid.slice_dt_s;
  return e;
}

FrenetAgentState MaskCentreAt(const FrenetAgentState& ego_now, double t_s) {
  FrenetAgentState c = ego_now;
  c.s_m = ego_now.s_m + ego_now.vs_mps * t_s;
  c.d_m = ego_now.d_m;
  c.heading_rad = 0.0;
  return c;
}

std::optional<std::pair<int, int>> MaskCellOf(const GridSpec& spec, const FrenetAgentState& centre, double s_m,
                                              double d_m) {
  const auto point = MaskPointOf(spec, centre, s_m, d_m);
  if (!point) return std::nullopt;
  return std::make_pair(static_cast<int>(std::floor(point->first)), static_cast<int>(std::floor(point->second)));
}

std::optional<std::pair<double, double>> MaskPointOf(const GridSpec& spec, const FrenetAgentState& centre,
                                                     double s_m, double d_m) {
  const double c = (s_m - centre.s_m) / spec.resolution_m + spec.cols / 2.0;
  const double r = spec.rows / 2.0 - (d_m - centre.d_m) / spec.resolution_m;
  const double cf = std::floor(c), rf = std::floor(r);
  if (!(cf >= 0 && cf < spec.cols && rf >= 0 && rf < spec.rows)) return std::nullopt;
  return std::make_pair(r, c);
}

Status EncodeDenseInput(const grid::GridEncoder& encoder, const FrenetAgentState& centre,
                        std::span<const FrenetAgentState> others, const RoadModel& road, float* out) {
  return encoder.EncodeState(centre, others, road, out);
}

Result<std::unique_ptr<ConstraintOracle>> MakeLearnedOracle(std::shared_ptr<LearnedModel> model,
                                                            const std::string& variant,
                                                            const grid::GridConfig& grid,
                                                            const LearnedOracleOptions& options) {
  const std::optional<LearnedVariant> v = ParseLearnedVariant(variant);
  if (!v) {
    return InvalidArgumentError("unknown learned oracle variant '" + variant +
                                "' (expected learned | learned_dense | learned_distilled)");
  }
  if (!model || !model->constraint || !model->dense || !model->density) {
    return FailedPreconditionError("learned oracle: the model has no networks");
  }
  if (*v == LearnedVariant::kDistilled && !model->distilled) {
    return FailedPreconditionError(
        "learned oracle: the model has no distilled student (learned_distilled): add one with `curb distill`");
  }
  if (options.batch_size < 1) return InvalidArgumentError("learned oracle: batch_size must be positive");
  CURB_RETURN_IF_ERROR(CheckCompatible(model->metadata, ExpectedInputsFor(grid)));
  CURB_ASSIGN_OR_RETURN(grid::GridEncoder encoder, grid::GridEncoder::Create(grid));
  return std::unique_ptr<ConstraintOracle>(
      std::make_unique<LearnedOracle>(std::move(model), std::move(encoder), *v, options));
}

Result<std::unique_ptr<ConstraintOracle>> LoadLearnedOracle(const std::string& model_dir, const std::string& variant,
                                                            const grid::GridConfig& grid,
                                                            const LearnedOracleOptions& options) {
  if (!ParseLearnedVariant(variant)) {
    return InvalidArgumentError("unknown learned oracle variant '" + variant +
                                "' (expected learned | learned_dense | learned_distilled)");
  }
  ConfigureTorchThreads(1);
  CURB_ASSIGN_OR_RETURN(std::shared_ptr<LearnedModel> model, LoadModelDirectory(model_dir, ExpectedInputsFor(grid)));
  return MakeLearnedOracle(std::move(model), variant, grid, options);
}

Result<std::unique_ptr<ConstraintOracle>> LoadLearnedOracle(const std::string& model_dir, const std::string& variant) {
  return LoadLearnedOracle(model_dir, variant, grid::GridConfig{});
}

}  // namespace curb::model
