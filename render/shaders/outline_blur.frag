// Temporal outlines, step 2b: the membership buffer blurred by a Gaussian whose radius
// follows the dilated stamp T at each pixel, r = u_scale·T pixels (σ = r/2), horizontally
// (HORIZONTAL) then vertically with the same per-pixel radius.
uniform sampler2D u_membership;  // HORIZONTAL: membership, stamp; else: the horizontal pass
uniform sampler2D u_dilated;     // distance², dilated stamp
uniform float u_scale;
uniform int u_radius;            // ⌈u_scale⌉, the largest radius
uniform ivec2 u_frame;
layout(location = 0) out float o_blurred;

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  float stamp = texelFetch(u_dilated, p, 0).g;
  float radius = u_scale * max(stamp, 0.0);
  float centre = texelFetch(u_membership, p, 0).r;
  if (stamp < 0.0 || radius < 0.5) {  // outside the band, or too old for an outline
    o_blurred = centre;
    return;
  }
  float sigma = 0.5 * radius;
  float sum = 0.0;
  float weights = 0.0;
  for (int d = -u_radius; d <= u_radius; ++d) {
    if (float(abs(d)) > radius) continue;
#ifdef HORIZONTAL
    ivec2 q = p + ivec2(d, 0);
#else
    ivec2 q = p + ivec2(0, d);
#endif
    float w = exp(-0.5 * float(d * d) / (sigma * sigma));
    float m = 0.0;
    if (all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, u_frame))) {
      m = texelFetch(u_membership, q, 0).r;
    }
    sum += w * m;
    weights += w;
  }
  o_blurred = sum / weights;
}
