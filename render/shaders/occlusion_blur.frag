// One step of the incremental blur (Paper A, eq. 13's G_ε * O) on the light-aligned
// occlusion grid: a grid texel stays on one light ray from step to step, so the kernel's
// mean (the shadow's drift away from the light) is the grid's shear, and what remains is
// its spread about the mean: the 9-point stencil with the step's covariance (STENCIL), or,
// for kernels wider than a texel, zero-mean taps of the elliptical kernel itself.
uniform sampler2D u_occlusion;  // O of the previous step; zero beyond the grid
uniform ivec2 u_grid;           // texels in use
layout(location = 0) out float o_blurred;

#ifdef STENCIL
uniform float u_stencil[9];  // offsets (−1, −1) … (1, 1), row-major

float fetch(ivec2 q) {
  return all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, u_grid))
             ? texelFetch(u_occlusion, q, 0).r
             : 0.0;
}

void main() {
  ivec2 q = ivec2(gl_FragCoord.xy);
  float sum = 0.0;
  for (int k = 0; k < 9; ++k) sum += u_stencil[k] * fetch(q + ivec2(k % 3 - 1, k / 3 - 1));
  o_blurred = sum;
}
#else
uniform vec2 u_size;  // allocated texels (the sampler's normalisation); zero beyond u_grid
uniform int u_tap_count;
uniform vec4 u_taps[32];  // offset (texels), weight, 0

void main() {
  vec2 q = gl_FragCoord.xy;
  float sum = 0.0;
  for (int k = 0; k < u_tap_count; ++k) {
    sum += u_taps[k].z * texture(u_occlusion, (q + u_taps[k].xy) / u_size).r;
  }
  o_blurred = sum;
}
#endif
