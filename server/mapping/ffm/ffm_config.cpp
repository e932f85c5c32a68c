#include "mapping/ffm/ffm_config.hpp"

namespace rmgs::mapping {

namespace {

FfmActivation parse_activation(const std::string& s) {
  if (s == "exp") return FfmActivation::kExp;
  if (s == "sigmoid") return FfmActivation::kSigmoid;
  if (s == "softplus") return FfmActivation::kSoftplus;
  if (s == "normalize") return FfmActivation::kNormalize;
  return FfmActivation::kNone;
}

// Reads outputs.<key> into `out` (whose values are the defaults). `required` outputs may
// not have an empty tensor name: the cascade needs them.
void parse_output(const core::ConfigNode& outputs, const std::string& key, bool required,
                  FfmOutput& out) {
  const auto s = outputs.optional_child(key);
  if (!s) return;
  out.tensor = s->get_or<std::string>("tensor", out.tensor);
  if (required && out.tensor.empty()) s->fail("tensor", "must name an output tensor");
  // 4096 channels is far above any attribute head; it only catches typos.
  out.first_channel = s->get_in_range<int>("first_channel", out.first_channel, 0, 4096);
  out.activation =
      parse_activation(s->get_choice("activation", to_string(out.activation),
                                     {"none", "exp", "sigmoid", "softplus", "normalize"}));
}

}  // namespace

const char* to_string(FfmActivation a) {
  switch (a) {
    case FfmActivation::kExp:
      return "exp";
    case FfmActivation::kSigmoid:
      return "sigmoid";
    case FfmActivation::kSoftplus:
      return "softplus";
    case FfmActivation::kNormalize:
      return "normalize";
    case FfmActivation::kNone:
      break;
  }
  return "none";
}

FfmConfig parse_ffm_config(const core::ConfigNode& s) {
  FfmConfig c;
  c.model_path = s.get_or<std::string>("model", c.model_path);
  c.opencv_fusion = s.get_or<bool>("opencv_fusion", c.opencv_fusion);
  if (const auto in = s.optional_child("input")) {
    c.current_input = in->get_or<std::string>("current", c.current_input);
    c.previous_input = in->get_or<std::string>("previous", c.previous_input);
    if (c.current_input.empty()) in->fail("current", "must name an input tensor");
    if (c.previous_input.empty()) in->fail("previous", "must name an input tensor");
    if (c.current_input == c.previous_input)
      in->fail("previous", "must differ from input.current ('" + c.current_input + "')");
    c.input_width = in->get_in_range<int>("width", c.input_width, 0, 16384);
    c.input_height = in->get_in_range<int>("height", c.input_height, 0, 16384);
    if ((c.input_width == 0) != (c.input_height == 0))
      in->fail(c.input_width == 0 ? "width" : "height",
               "width and height must both be 0 (the image's size) or both be set");
    c.bgr = in->get_choice("channel_order", "rgb", {"rgb", "bgr"}) == "bgr";
    c.input_scale = in->get_in_range<double>("scale", c.input_scale, 1e-12, 1e6);
    if (in->has("mean")) {
      const auto m = in->get_fixed_list("mean", 3);
      for (int i = 0; i < 3; ++i)
        c.mean[i] = m[i];
    }
    if (in->has("std")) {
      const auto d = in->get_fixed_list("std", 3);
      for (int i = 0; i < 3; ++i) {
        if (!(d[i] > 0.0)) in->fail("std", "components must be > 0");
        c.stddev[i] = d[i];
      }
    }
  }
  if (const auto out = s.optional_child("outputs")) {
    parse_output(*out, "scale_ratio", true, c.scale_ratio);
    parse_output(*out, "quaternion", true, c.quaternion);
    parse_output(*out, "opacity", true, c.opacity);
    parse_output(*out, "sh_dc", true, c.sh_dc);
    parse_output(*out, "sh_rest", false, c.sh_rest);
    parse_output(*out, "validity", false, c.validity);
    if (const auto r = out->optional_child("sh_rest")) {
      c.sh_rest_degree = r->get_in_range<int>("degree", c.sh_rest_degree, 0, 3);
      if (!c.sh_rest.tensor.empty() && c.sh_rest_degree == 0)
        r->fail("degree", "must be 1, 2 or 3 when sh_rest.tensor is set");
    }
    if (const auto v = out->optional_child("validity"))
      c.validity_threshold = v->get_in_range<double>("threshold", c.validity_threshold, -1e6, 1e6);
  }
  s.check_no_unknown_keys();
  return c;
}

}  // namespace rmgs::mapping
