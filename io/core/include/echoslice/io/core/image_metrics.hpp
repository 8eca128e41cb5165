#pragma once
// How far one frame is from another: the peak signal-to-noise ratio of their RGB channels
// (the benchmarks' measure of a budgeted frame against the full-quality one).

#include "echoslice/io/core/rgba_image.hpp"

namespace echoslice::io {

// 10·log10(255² / MSE) over the R, G and B of every pixel, in dB; 99 for identical images.
// The images have the same size (asserted).
double psnr_db(const RgbaImage& a, const RgbaImage& b);

}  // namespace echoslice::io
