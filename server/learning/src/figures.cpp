#include "curb/learning/figures.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "curb/grid/grid_image.hpp"
#include "curb/learning/demo_store.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/planner/rule_based_oracle.hpp"

namespace curb::learning {
namespace fs = std::filesystem;
namespace {

cv::Mat ToBgr(const cv::Mat& m) {
  if (m.channels() == 3) return m;
  cv::Mat out;
  cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  return out;
}

void Label(cv::Mat& img, const std::string& text) {
  cv::putText(img, text, cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

cv::Mat Row(const std::vector<cv::Mat>& parts) {
  std::vector<cv::Mat> with_gaps;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i) with_gaps.push_back(cv::Mat(parts[i].rows, 4, CV_8UC3, cv::Scalar(255, 255, 255)));
    with_gaps.push_back(ToBgr(parts[i]));
  }
  cv::Mat out;
  cv::hconcat(with_gaps, out);
  return out;
}

cv::Mat Column(const std::vector<cv::Mat>& rows) {
  std::vector<cv::Mat> with_gaps;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (i) with_gaps.push_back(cv::Mat(4, rows[i].cols, CV_8UC3, cv::Scalar(255, 255, 255)));
    with_gaps.push_back(rows[i]);
  }
  cv::Mat out;
  cv::vconcat(with_gaps, out);
  return out;
}

// The state picture of a slice with the free cells (probability >= 128) tinted green.
Result<cv::Mat> FreeOverlay(const std::vector<float>& state_grid, const std::vector<std::uint8_t>& free,
                            const GridSpec& spec, int scale, double road_edge_value) {
  CURB_ASSIGN_OR_RETURN(cv::Mat img, grid::GridToImage(state_grid.data(), spec, scale, road_edge_value));
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const std::uint8_t p = free[static_cast<std::size_t>((y / scale) * spec.cols + x / scale)];
      cv::Vec3b& px = img.at<cv::Vec3b>(y, x);
      if (p >= 128 && px == cv::Vec3b(0, 0, 0)) px = cv::Vec3b(0, 110, 0);
    }
  }
  return img;
}

}  // namespace

Result<std::vector<std::string>> WriteFigures(const FigureOptions& options) {
  auto log = [&](const std::string& s) {
    if (options.log) {
      options.log(s);
    } else {
      std::printf("%s\n", s.c_str());
    }
  };
  model::ConfigureTorchThreads(1);
  CURB_ASSIGN_OR_RETURN(model::ModelMetadata md, model::ReadModelMetadata(options.model_dir));
  CURB_ASSIGN_OR_RETURN(TrainConfig train,
                        ParseTrainConfig(md.training_config, options.model_dir + "/model.yaml: training_config"));
  CURB_ASSIGN_OR_RETURN(std::shared_ptr<model::LearnedModel> net,
                        model::LoadModelDirectory(options.model_dir, model::ExpectedInputsFor(train.grid)));
  CURB_ASSIGN_OR_RETURN(grid::GridEncoder encoder, grid::GridEncoder::Create(train.grid));
  DemonstrationConfig dc = MakeDemonstrationConfig(train);
  dc.frame_stride = 1;
  CURB_ASSIGN_OR_RETURN(DemoStore store, LoadDemoStore({options.data_path}, dc, train.grid));
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec) return NotFoundError(options.out_dir + ": cannot create output directory");

  // The scene: the requested one, else the one with the most others near the ego at t = 0.
  int chosen = -1;
  if (options.vehicle) {
    for (std::size_t i = 0; i < store.demos.size(); ++i) {
      if (store.demos[i].ego_id == *options.vehicle && (!options.frame || store.demos[i].frame == *options.frame)) {
        chosen = static_cast<int>(i);
        break;
      }
    }
    if (chosen < 0) return NotFoundError(options.data_path + ": no demonstration of vehicle " +
                                         std::to_string(*options.vehicle) +
                                         (options.frame ? " at frame " + std::to_string(*options.frame) : ""));
  } else {
    int best = -1;
    for (std::size_t i = 0; i < store.demos.size(); ++i) {
      int near = 0;
      for (const auto& o : store.others[i][0]) {
        near += std::abs(o.s_m - store.expert[i][0].s_m) < 20.0 && std::abs(o.d_m - store.expert[i][0].d_m) < 6.0;
      }
      if (near > best) {
        best = near;
        chosen = static_cast<int>(i);
      }
    }
  }
  const auto ci = static_cast<std::size_t>(chosen);
  const Demonstration& demo = store.demos[ci];
  const RoadModel& road = store.road(ci);
  const GridSpec& spec = train.grid.spec;
  const int scale = options.scale;
  log("[figures] scene: " + demo.window_name + " vehicle " + std::to_string(demo.ego_id) + " frame " +
      std::to_string(demo.frame));
  std::vector<std::string> written;

  // Figure 2.
  {
    torch::NoGradGuard no_grad;
    const std::size_t per = encoder.floats_per_grid();
    std::vector<float> grids(2 * per);
    CURB_RETURN_IF_ERROR(encoder.Encode(store.expert[ci][0], store.others[ci][0], road, grids.data()));
    std::vector<FrenetAgentState> close;
    if (!TooCloseOthers(store, chosen, 0, train.figure2.gap_m, close)) {
      return FailedPreconditionError("figure 2: the scene has no other vehicle to move");
    }
    CURB_RETURN_IF_ERROR(encoder.Encode(store.expert[ci][0], close, road, grids.data() + per));
    const torch::Tensor x = torch::from_blob(grids.data(), {2, grid::kNumChannels, spec.rows, spec.cols});
    const torch::Tensor recon = net->density->Decode(net->density->Encode(x).mean).contiguous();
    const torch::Tensor score = net->density->Rmse(x, recon);
    std::vector<float> rec(recon.data_ptr<float>(), recon.data_ptr<float>() + 2 * per);
    // The colour picture shows markings of exactly the divider / edge values: snap the
    // reconstruction's marking channel to the nearest of {0, divider, edge}.
    const std::size_t plane = encoder.floats_per_channel();
    const float divider = static_cast<float>(train.grid.divider_value), edge = static_cast<float>(train.grid.road_edge_value);
    for (int i = 0; i < 2; ++i) {
      float* m = rec.data() + i * per + grid::kLaneMarkings * plane;
      for (std::size_t j = 0; j < plane; ++j) {
        m[j] = m[j] < 0.5f * divider ? 0.0f : (m[j] < 0.5f * (divider + edge) ? divider : edge);
      }
    }
    std::vector<cv::Mat> rows;
    const char* names[2] = {"expert", "too close"};
    for (int i = 0; i < 2; ++i) {
      const float* in = grids.data() + i * per;
      const float* out = rec.data() + i * per;
      CURB_ASSIGN_OR_RETURN(cv::Mat a, grid::GridToImage(in, spec, scale, train.grid.road_edge_value));
      CURB_ASSIGN_OR_RETURN(cv::Mat b, grid::GridToImage(out, spec, scale, train.grid.road_edge_value));
      CURB_ASSIGN_OR_RETURN(cv::Mat c, grid::ChannelToImage(in, spec, 0.0, 1.0, scale));
      CURB_ASSIGN_OR_RETURN(cv::Mat d, grid::ChannelToImage(out, spec, 0.0, 1.0, scale));
      char text[128];
      std::snprintf(text, sizeof(text), "%s input", names[i]);
      Label(a, text);
      std::snprintf(text, sizeof(text), "reconstruction, RMSE %.4f (p_th %.4f)", score[i].item<double>(),
                    md.ood_threshold);
      Label(b, text);
      c = ToBgr(c);
      d = ToBgr(d);
      Label(c, "input: others occupancy");
      Label(d, "reconstruction: others occupancy");
      rows.push_back(Row({a, b, c, d}));
    }
    const std::string path = (fs::path(options.out_dir) / "fig2_vae.png").string();
    CURB_RETURN_IF_ERROR(grid::WritePng(Column(rows), path));
    written.push_back(path);
    log("[figures] " + path + ": expert RMSE " + std::to_string(score[0].item<double>()) + ", too close RMSE " +
        std::to_string(score[1].item<double>()));
  }

  // Figure 3.
  {
    CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> dense_oracle,
                          model::MakeLearnedOracle(net, "learned_dense", train.grid));
    CURB_ASSIGN_OR_RETURN(DrivableMask dense_mask, dense_oracle->DrivableArea(demo.scene, road));
    CURB_ASSIGN_OR_RETURN(RuleBasedOracle rule, RuleBasedOracle::Create(RuleBasedConfig{}));
    CURB_ASSIGN_OR_RETURN(DrivableMask rule_mask, rule.DrivableArea(demo.scene, road));
    const FrenetAgentState& now = store.ego_now[ci];
    const std::size_t plane = encoder.floats_per_channel();
    std::vector<cv::Mat> rows;
    std::vector<LabelledPair> cells(plane);
    for (int k = 0; k < train.grid.num_slices; ++k) {
      const double t = k * train.grid.slice_dt_s;
      const FrenetAgentState centre = model::MaskCentreAt(now, t);
      for (int r = 0; r < spec.rows; ++r) {
        for (int c = 0; c < spec.cols; ++c) {
          LabelledPair& p = cells[static_cast<std::size_t>(r * spec.cols + c)];
          p.demo = chosen;
          p.slice = k;
          p.ego = store.expert[ci][0];
          p.ego.s_m = centre.s_m + (c + 0.5 - spec.cols / 2.0) * spec.resolution_m;
          p.ego.d_m = centre.d_m + (spec.rows / 2.0 - r - 0.5) * spec.resolution_m;
          p.ego.heading_rad = 0.0;
          p.ego.vs_mps = now.vs_mps;
          p.ego.vd_mps = 0.0;
        }
      }
      CURB_ASSIGN_OR_RETURN(std::vector<double> logits, FreeLogits(net->constraint, store, encoder, cells, 256));
      std::vector<std::uint8_t> g_free(plane);
      for (std::size_t i = 0; i < plane; ++i) g_free[i] = logits[i] >= md.free_logit_threshold ? 255 : 0;
      std::vector<float> state(encoder.floats_per_grid(), 0.0f);
      CURB_RETURN_IF_ERROR(encoder.EncodeState(centre, store.others[ci][static_cast<std::size_t>(k)], road, state.data()));
      CURB_ASSIGN_OR_RETURN(cv::Mat a, FreeOverlay(state, g_free, spec, scale, train.grid.road_edge_value));
      CURB_ASSIGN_OR_RETURN(cv::Mat b, FreeOverlay(state, dense_mask.slices[static_cast<std::size_t>(k)].free_probability,
                                                   spec, scale, train.grid.road_edge_value));
      CURB_ASSIGN_OR_RETURN(cv::Mat c, FreeOverlay(state, rule_mask.slices[static_cast<std::size_t>(k)].free_probability,
                                                   spec, scale, train.grid.road_edge_value));
      char text[64];
      std::snprintf(text, sizeof(text), "g, t = %.1f s", t);
      Label(a, text);
      std::snprintf(text, sizeof(text), "dense, t = %.1f s", t);
      Label(b, text);
      std::snprintf(text, sizeof(text), "rule-based, t = %.1f s", t);
      Label(c, text);
      rows.push_back(Row({a, b, c}));
    }
    const std::string path = (fs::path(options.out_dir) / "fig3_drivable_area.png").string();
    CURB_RETURN_IF_ERROR(grid::WritePng(Column(rows), path));
    written.push_back(path);
    log("[figures] " + path + " (dense OOD score " + std::to_string(dense_mask.ood_score) +
        (dense_mask.out_of_distribution ? ", out of distribution)" : ", in distribution)"));
  }
  return written;
}

}  // namespace curb::learning
