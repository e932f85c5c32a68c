#include "service/session_mode.hpp"

#include "core/error.hpp"

namespace rmgs::service {

frontend::FrontendMode session_mode(v1::TrackingMode requested, frontend::FrontendMode configured,
                                    bool has_camera) {
  switch (requested) {
    case v1::TRACKING_MODE_LIO:
      return frontend::FrontendMode::kLio;
    case v1::TRACKING_MODE_LIVO:
      if (!has_camera) throw core::InputError("mode: LIVO needs a camera in the sensor config");
      return frontend::FrontendMode::kLivo;
    default:
      return has_camera ? configured : frontend::FrontendMode::kLio;
  }
}

}  // namespace rmgs::service
