// One step of the incremental blur (Paper A, eq. 13's G_ε * O) on the light-aligned
// occlusion grid: a grid texel stays on one light ray from step to step, so the kernel's
// mean (the shadow's drift away from the light) is the grid's shear, and what remains is
// its spread, zero-mean taps in texels (a 9-point stencil with the steps' covariance).
uniform sampler2D u_occlusion;  // O of the previous step, bilinear, zero beyond its edges
uniform vec2 u_size;            // allocated texels
uniform int u_tap_count;
uniform vec4 u_taps[32];  // offset (texels), weight, 0
layout(location = 0) out float o_blurred;

void main() {
  vec2 q = gl_FragCoord.xy;
  float sum = 0.0;
  for (int k = 0; k < u_tap_count; ++k) {
    sum += u_taps[k].z * texture(u_occlusion, (q + u_taps[k].xy) / u_size).r;
  }
  o_blurred = sum;
}
