#include "eval/heldout_report.hpp"

#include <cstdio>
#include <stdexcept>

namespace rmgs::eval {

namespace {

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

HeldoutReport evaluate_heldout(const std::vector<HeldoutView>& views,
                               const HeldoutEvalOptions& options) {
  if (!options.lpips_model_path.empty())
    throw std::runtime_error("evaluate_heldout: LPIPS evaluation is not implemented yet (model '" +
                             options.lpips_model_path + "'); leave the LPIPS model path empty");
  if (views.empty()) throw std::invalid_argument("evaluate_heldout: no held-out views");
  HeldoutReport r;
  r.lpips_note = kLpipsNoModelNote;
  for (const HeldoutView& v : views) {
    ViewScore s;
    s.name = v.name;
    s.stamp_ns = v.stamp_ns;
    try {
      s.psnr = psnr(v.rendered, v.reference, v.mask);
      s.ssim = ssim(v.rendered, v.reference, v.mask);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("evaluate_heldout: view '" + v.name + "': " + e.what());
    }
    r.psnr_mean += s.psnr;
    r.ssim_mean += s.ssim;
    r.views.push_back(std::move(s));
  }
  r.psnr_mean /= double(views.size());
  r.ssim_mean /= double(views.size());
  return r;
}

std::string format_heldout_markdown(const HeldoutReport& report) {
  std::string out = "| view | stamp_ns | PSNR (dB) | SSIM |\n|---|---:|---:|---:|\n";
  for (const ViewScore& v : report.views)
    out += "| " + v.name + " | " + std::to_string(v.stamp_ns) + " | " + fixed(v.psnr, 2) + " | " +
           fixed(v.ssim, 4) + " |\n";
  out += "| mean | | " + fixed(report.psnr_mean, 2) + " | " + fixed(report.ssim_mean, 4) + " |\n";
  out += "\n" + report.lpips_note + "\n";
  out +=
      "psnr_mean=" + fixed(report.psnr_mean, 4) + " ssim_mean=" + fixed(report.ssim_mean, 4) + "\n";
  return out;
}

nlohmann::json heldout_report_json(const HeldoutReport& report) {
  nlohmann::json views = nlohmann::json::array();
  for (const ViewScore& v : report.views)
    views.push_back(
        {{"name", v.name}, {"stamp_ns", v.stamp_ns}, {"psnr", v.psnr}, {"ssim", v.ssim}});
  return {{"views", views},
          {"view_count", report.views.size()},
          {"psnr_mean", report.psnr_mean},
          {"ssim_mean", report.ssim_mean},
          {"lpips_mean", nullptr},
          {"lpips_note", report.lpips_note}};
}

}  // namespace rmgs::eval
