#include "eval/heldout_report.hpp"

#include "eval/lpips.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace rmgs::eval {

namespace {

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// The least-squares gain of `r` onto `t` over the masked pixels, and the gained render.
RgbImage gained(const RgbImage& r, const RgbImage& t, const std::vector<std::uint8_t>& mask,
                double* gain) {
  double rt = 0, rr = 0;
  for (std::size_t p = 0; p < r.pixels(); ++p) {
    if (!mask.empty() && !mask[p]) continue;
    for (int c = 0; c < 3; ++c) {
      rt += double(r.rgb[3 * p + c]) * t.rgb[3 * p + c];
      rr += double(r.rgb[3 * p + c]) * r.rgb[3 * p + c];
    }
  }
  *gain = rr > 0 ? std::clamp(rt / rr, 0.5, 2.0) : 1.0;
  RgbImage out = r;
  for (float& v : out.rgb)
    v = std::clamp(float(v * *gain), 0.f, 1.f);
  return out;
}

}  // namespace

HeldoutReport evaluate_heldout(const std::vector<HeldoutView>& views,
                               const HeldoutEvalOptions& options) {
  if (views.empty()) throw std::invalid_argument("evaluate_heldout: no held-out views");
  std::unique_ptr<LpipsModel> lpips;
  if (!options.lpips_model_path.empty())
    lpips =
        std::make_unique<LpipsModel>(LpipsConfig{options.lpips_model_path, options.lpips_input_a,
                                                 options.lpips_input_b, options.lpips_output});
  HeldoutReport r;
  r.lpips_note = lpips ? "LPIPS: model " + options.lpips_model_path : kLpipsNoModelNote;
  double lpips_sum = 0;
  for (const HeldoutView& v : views) {
    ViewScore s;
    s.name = v.name;
    s.stamp_ns = v.stamp_ns;
    try {
      s.psnr = psnr(v.rendered, v.reference, v.mask);
      s.ssim = ssim(v.rendered, v.reference, v.mask);
      const RgbImage g = gained(v.rendered, v.reference, v.mask, &s.gain);
      s.psnr_aligned = psnr(g, v.reference, v.mask);
      s.ssim_aligned = ssim(g, v.reference, v.mask);
      if (lpips) {
        s.lpips = lpips->distance(v.rendered, v.reference);
        lpips_sum += *s.lpips;
      }
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("evaluate_heldout: view '" + v.name + "': " + e.what());
    }
    r.psnr_mean += s.psnr;
    r.ssim_mean += s.ssim;
    r.psnr_aligned_mean += s.psnr_aligned;
    r.ssim_aligned_mean += s.ssim_aligned;
    r.views.push_back(std::move(s));
  }
  r.psnr_mean /= double(views.size());
  r.ssim_mean /= double(views.size());
  r.psnr_aligned_mean /= double(views.size());
  r.ssim_aligned_mean /= double(views.size());
  if (lpips) r.lpips_mean = lpips_sum / double(views.size());
  return r;
}

std::string format_heldout_markdown(const HeldoutReport& report) {
  const bool with_lpips = report.lpips_mean.has_value();
  std::string out = "| view | stamp_ns | PSNR (dB) | SSIM | gain | PSNR aligned | SSIM aligned |";
  out += with_lpips ? " LPIPS |\n|---|---:|---:|---:|---:|---:|---:|---:|\n"
                    : "\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const ViewScore& v : report.views) {
    out += "| " + v.name + " | " + std::to_string(v.stamp_ns) + " | " + fixed(v.psnr, 2) + " | " +
           fixed(v.ssim, 4) + " | " + fixed(v.gain, 4) + " | " + fixed(v.psnr_aligned, 2) + " | " +
           fixed(v.ssim_aligned, 4) + " |";
    out += with_lpips ? " " + fixed(v.lpips.value_or(0), 4) + " |\n" : "\n";
  }
  out += "| mean | | " + fixed(report.psnr_mean, 2) + " | " + fixed(report.ssim_mean, 4) + " | | " +
         fixed(report.psnr_aligned_mean, 2) + " | " + fixed(report.ssim_aligned_mean, 4) + " |";
  out += with_lpips ? " " + fixed(*report.lpips_mean, 4) + " |\n" : "\n";
  out += "\n" + report.lpips_note + "\n";
  out +=
      "psnr_mean=" + fixed(report.psnr_mean, 4) + " ssim_mean=" + fixed(report.ssim_mean, 4) + "\n";
  return out;
}

nlohmann::json heldout_report_json(const HeldoutReport& report) {
  nlohmann::json views = nlohmann::json::array();
  for (const ViewScore& v : report.views)
    views.push_back({{"name", v.name},
                     {"stamp_ns", v.stamp_ns},
                     {"psnr", v.psnr},
                     {"ssim", v.ssim},
                     {"gain", v.gain},
                     {"psnr_aligned", v.psnr_aligned},
                     {"ssim_aligned", v.ssim_aligned},
                     {"lpips", v.lpips ? nlohmann::json(*v.lpips) : nlohmann::json()}});
  return {{"views", views},
          {"view_count", report.views.size()},
          {"psnr_mean", report.psnr_mean},
          {"ssim_mean", report.ssim_mean},
          {"psnr_aligned_mean", report.psnr_aligned_mean},
          {"ssim_aligned_mean", report.ssim_aligned_mean},
          {"lpips_mean", report.lpips_mean ? nlohmann::json(*report.lpips_mean) : nlohmann::json()},
          {"lpips_note", report.lpips_note}};
}

}  // namespace rmgs::eval
