#include "echoslice/io/core/image_metrics.hpp"

#include <algorithm>
#include <cmath>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io {

double psnr_db(const RgbaImage& a, const RgbaImage& b) {
  ECHOSLICE_ASSERT(a.width == b.width && a.height == b.height && a.pixels.size() == b.pixels.size(),
                   "PSNR of images of one size");
  double sum = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); i += 4) {
    for (std::size_t c = 0; c < 3; ++c) {
      const double d = double(a.pixels[i + c]) - double(b.pixels[i + c]);
      sum += d * d;
    }
  }
  const double mse =
      sum / (3.0 * static_cast<double>(std::max<std::size_t>(a.pixels.size() / 4, 1)));
  return mse == 0.0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace echoslice::io
