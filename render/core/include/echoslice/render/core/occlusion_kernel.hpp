#pragma once
// The elliptical occlusion kernel G_ε of multidirectional occlusion shading (Paper A, A.3):
// the section of the light's scattering cone (aperture θ, tilt α from the view axis) with the
// previous slab, at distance d. GL-free: the renderer uploads its taps; tests check it against
// a brute-force cone–plane intersection.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <glm/mat2x2.hpp>
#include <glm/vec2.hpp>

#include "echoslice/io/core/result.hpp"

namespace echoslice::render {

enum class Falloff {
  Linear,    // W = 1 − k (eqs. 10–11)
  Gaussian,  // W = exp(−k² / (2σ²)), σ = 1/3: the linear fall-off's k smoothed (Fig. 7b)
};

// A light in eye space. Tilt is the angle between the direction to the light and the
// direction to the viewer; azimuth is the direction of its projection on the image,
// counter-clockwise from image-up (so 12 means 12° left of vertical). A tilt beyond 90° + θ
// puts the light behind the volume: slices are then traversed back to front.
struct Light {
  bool enabled = true;
  double tilt_deg = 25.0;     // 20–30° above the viewer (O'Shea et al.)
  double azimuth_deg = 12.0;  // 12° left of vertical (Sun and Perona; Mamassian and Goutcher)
  double aperture_deg = 10.0;
  Falloff falloff = Falloff::Gaussian;
};

// Tilt within [0, 90° − θ) or (90° + θ, 180°], aperture within (0°, 45°); messages name the
// configuration key (light.tilt, light.aperture, light.azimuth).
io::Status validate_light(const Light& light);
// Whether the light lies behind the volume (tilt > 90°), and the tilt the kernel then uses.
bool light_behind(const Light& light);
double kernel_tilt_deg(const Light& light);

// Eqs. 2–9 for the cone whose apex lies on the receiving slab, axis tilted by α, meeting the
// previous slab at distance d. Along the major axis (the light's image direction), from the
// apex's projection: the axis hits the slab at O = d·tan α; the ellipse spans a1 before O and
// a2 beyond it, its centre C lies |OC| = (a2 − a1)/2 beyond O.
struct ConeSection {
  double radius = 0.0;         // R, eq. 2
  double a1 = 0.0;             // eq. 3
  double a2 = 0.0;             // eq. 4
  double semi_major = 0.0;     // A, eq. 5
  double semi_minor = 0.0;     // B, eqs. 6–9
  double centre_offset = 0.0;  // |OC|
  double axis_offset = 0.0;    // |apex projection → O| = d·tan α
};
ConeSection cone_section(double tilt_rad, double aperture_rad, double distance);

// Eqs. 10–11 in the ellipse's frame (origin C, x toward O along the major axis, y across):
// the larger root k of (x − (1 − k)|OC|)²/A² + y²/B² = k², then W(k); 0 outside (k > 1).
double kernel_weight(const ConeSection& section, Falloff falloff, double x, double y);

struct KernelTap {
  glm::dvec2 offset;  // image-plane metres (right, up) from the receiving point's projection
  double weight = 0.0;
};

// G_ε for slab distance `distance`: weights sampled at the centres of a taps_per_axis² grid
// over the ellipse's bounding rectangle, those inside kept, normalised to unit sum; the major
// axis along the light's image direction, the ellipse beyond O away from the receiver's
// projection (the shadow falls away from the light).
struct OcclusionKernel {
  ConeSection section;
  glm::dvec2 major_axis{0.0, 1.0};  // unit, image plane (right, up), towards the light
  double distance = 0.0;
  std::vector<KernelTap> taps;
};
OcclusionKernel build_occlusion_kernel(const Light& light, double distance, int taps_per_axis = 5);

// The kernel's first two moments: the weighted mean offset (towards the light) and the
// covariance about it. Composing the kernel m times adds them up m-fold (independent
// steps), which is how the renderer applies several planes' blurring at once.
struct KernelMoments {
  glm::dvec2 mean{0.0};        // metres
  glm::dmat2 covariance{0.0};  // metres²
};
KernelMoments kernel_moments(const OcclusionKernel& kernel);

// The 9-point stencil on offsets {−1, 0, 1}² (texels) with zero mean and covariance
// `covariance` (texels²), weights in row-major order from (−1, −1); none where the
// covariance is too large (or not positive semi-definite) for non-negative weights:
// |c_xy| ≤ c_xx, |c_xy| ≤ c_yy and c_xx + c_yy − |c_xy| ≤ 1. Exact in both moments, so
// a blur narrower than a texel adds no numerical diffusion beyond its own variance.
std::optional<std::array<double, 9>> covariance_stencil(const glm::dmat2& covariance);

const char* falloff_name(Falloff falloff);

}  // namespace echoslice::render
