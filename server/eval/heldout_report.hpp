// The held-out view evaluation report (issue 5): per-view PSNR and SSIM between each
// held-out view rendered at its estimated pose and its recorded image, their means, a
// markdown table and a JSON object. Rendering itself is the caller's: this module takes the
// images.
//
// LPIPS: with an LPIPS ONNX model path (eval/lpips.hpp: the user's export; RMGS ships no
// weights) every view also gets its LPIPS distance; with an empty path the report says
// "LPIPS: not computed (no model path given)".
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "eval/image_metrics.hpp"

namespace rmgs::eval {

struct HeldoutView {
  std::string name;           // e.g. "kf_12"
  std::int64_t stamp_ns = 0;  // the keyframe's stamp
  RgbImage rendered, reference;
  std::vector<std::uint8_t> mask;  // optional (empty = every pixel); see image_metrics.hpp
};

struct HeldoutEvalOptions {
  std::string lpips_model_path;                              // empty: LPIPS not computed
  std::string lpips_input_a = "in0", lpips_input_b = "in1";  // the export's input names
  std::string lpips_output;                                  // empty: the network's output
};

struct ViewScore {
  std::string name;
  std::int64_t stamp_ns = 0;
  double psnr = 0;  // dB, capped at kPsnrCapDb
  double ssim = 0;
  // Exposure-aligned: the render times the one gain g that best fits the reference in least
  // squares (g = Σ r·t / Σ r·r over the masked pixels, clamped to [0.5, 2]), then clamped to
  // [0, 1]. A held-out image's exposure (auto-exposure, the simulator's exposure drift) is a
  // per-image unknown that no map can predict, as a trajectory's frame is for ATE; one scalar
  // per view cannot fix structure, so the aligned score still measures the map.
  double gain = 1;
  double psnr_aligned = 0;
  double ssim_aligned = 0;
  std::optional<double> lpips;  // raw render against the reference; unset without a model
};

struct HeldoutReport {
  std::vector<ViewScore> views;  // in input order
  // Means over views of the per-view values (as 3DGS reports them; not PSNR of the pooled
  // MSE).
  double psnr_mean = 0;
  double ssim_mean = 0;
  double psnr_aligned_mean = 0, ssim_aligned_mean = 0;  // exposure-aligned (ViewScore)
  std::optional<double> lpips_mean;
  std::string lpips_note;  // which model gave LPIPS, or why it has no value
};

inline constexpr const char* kLpipsNoModelNote = "LPIPS: not computed (no model path given)";

// Scores every view. Throws std::invalid_argument when `views` is empty or a view's images
// do not match (the message names the view), and LpipsModel's errors for a bad model.
HeldoutReport evaluate_heldout(const std::vector<HeldoutView>& views,
                               const HeldoutEvalOptions& options = {});

// A markdown table: header "| view | stamp_ns | PSNR (dB) | SSIM | gain | PSNR aligned |
// SSIM aligned |", one row per view, a last row "| mean | | <psnr> | <ssim> | | <psnr a> |
// <ssim a> |" (PSNR 2 decimals, SSIM and gain 4), a blank line, the LPIPS note, and a final
// "psnr_mean=<v> ssim_mean=<v>" line (raw, 4 decimals each), each line ending in '\n'. With
// LPIPS, each row and the mean row end in one more column "| <lpips> |" (4 decimals).
std::string format_heldout_markdown(const HeldoutReport& report);

// {"views": [{"name", "stamp_ns", "psnr", "ssim"}...], "view_count", "psnr_mean",
//  "ssim_mean", "psnr_aligned_mean", "ssim_aligned_mean", "lpips_mean" (null without a
//  model), "lpips_note"}; each view also has "gain", "psnr_aligned", "ssim_aligned", "lpips".
nlohmann::json heldout_report_json(const HeldoutReport& report);

}  // namespace rmgs::eval
