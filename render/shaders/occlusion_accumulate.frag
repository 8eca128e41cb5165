// O = B + the step's opacity (Paper A, eq. 14): each grid texel's light ray meets the
// step's middle plane at a frame position; the frame-resolution opacity is averaged over
// the texel's footprint there (four bilinear taps a quarter footprint from its centre).
uniform sampler2D u_blurred;  // B
uniform sampler2D u_alpha;    // the step's summed opacity, frame resolution, zero outside
uniform vec2 u_frame_size;    // pixels
uniform vec2 u_frame_centre;  // pixels
uniform float u_pixels_per_metre;  // at the step's middle plane
uniform vec2 u_grid_origin;        // metres
uniform float u_grid_texel;        // metres per grid texel
uniform vec2 u_step_drift;         // the grid's shear at this step, metres
layout(location = 0) out float o_occlusion;

void main() {
  vec2 q = gl_FragCoord.xy;
  vec2 lateral = u_grid_origin + q * u_grid_texel - u_step_drift;
  vec2 p = u_frame_centre + lateral * u_pixels_per_metre;
  float r = 0.25 * u_grid_texel * u_pixels_per_metre;
  float mean = 0.25 * (texture(u_alpha, (p + vec2(-r, -r)) / u_frame_size).r +
                       texture(u_alpha, (p + vec2(r, -r)) / u_frame_size).r +
                       texture(u_alpha, (p + vec2(-r, r)) / u_frame_size).r +
                       texture(u_alpha, (p + vec2(r, r)) / u_frame_size).r);
  o_occlusion = texelFetch(u_blurred, ivec2(q), 0).r + mean;
}
