#include "hil/render/camera.hpp"

#include <algorithm>

namespace hil::render {

Camera headCamera() {
  Camera c;
  c.eye = {0.12, 0.0, 1.45};
  c.target = {0.75, 0.0, 0.72};
  c.fovy_deg = 60.0;
  return c;
}

Camera overviewCamera() {
  Camera c;
  c.eye = {1.95, 1.35, 1.65};
  c.target = {0.45, 0.0, 0.85};
  c.fovy_deg = 45.0;
  return c;
}

Camera operatorCamera() {
  Camera c;
  c.eye = {-1.45, -1.35, 1.75};
  c.target = {-2.75, 0.0, 0.85};
  c.fovy_deg = 45.0;
  return c;
}

std::vector<NamedCamera> standardCameras() {
  return {{"head", "avatar head camera", headCamera()},
          {"overview", "avatar and table", overviewCamera()},
          {"operator", "operator station", operatorCamera()}};
}

Camera CameraPath::at(double t) const {
  if (keys.empty()) return Camera{};
  if (t <= keys.front().first) return keys.front().second;
  if (t >= keys.back().first) return keys.back().second;
  const auto next =
      std::find_if(keys.begin(), keys.end(), [t](const auto& k) { return k.first > t; });
  const auto prev = next - 1;
  const double s = (t - prev->first) / (next->first - prev->first);
  Camera c = prev->second;
  c.eye = (1.0 - s) * prev->second.eye + s * next->second.eye;
  c.target = (1.0 - s) * prev->second.target + s * next->second.target;
  c.up = ((1.0 - s) * prev->second.up + s * next->second.up).normalized();
  c.fovy_deg = (1.0 - s) * prev->second.fovy_deg + s * next->second.fovy_deg;
  return c;
}

}  // namespace hil::render
