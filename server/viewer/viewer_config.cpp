#include "viewer/viewer_config.hpp"

namespace rmgs::viewer {

ViewerConfig parse_viewer_config(const core::ConfigNode& s) {
  ViewerConfig c;
  c.tile_size_m = s.get_in_range<double>("tile_size_m", c.tile_size_m, 0.1, 1000.0);
  c.publish_period_s = s.get_in_range<double>("publish_period_s", c.publish_period_s, 0.01, 60.0);
  c.send_buffer_bytes = std::size_t(s.get_in_range<std::int64_t>(
      "send_buffer_bytes", std::int64_t(c.send_buffer_bytes), 65536, std::int64_t(1) << 30));
  c.sh1 = s.get_or<bool>("sh1", c.sh1);
  c.web_root = s.get_or<std::string>("web_root", c.web_root);
  s.check_no_unknown_keys();
  return c;
}

}  // namespace rmgs::viewer
