// The accumulated (premultiplied) volume over the straight-colour background; with OUTLINES,
// temporal outlines over both where the blurred and the original membership differ.
in vec2 v_uv;
uniform sampler2D u_accumulated;
uniform vec3 u_background;
layout(location = 0) out vec4 o_colour;

#ifdef OUTLINES
uniform sampler2D u_membership;  // membership, stamp
uniform sampler2D u_blurred;     // membership blurred by the recency-sized Gaussian
uniform sampler2D u_dilated;     // distance², dilated stamp T
uniform sampler1D u_bands;       // band colours, most recent first
uniform int u_band_count;
uniform ivec4 u_outline_rect;  // x0, y0, x1, y1: where the outline passes ran this frame
#endif

void main() {
#ifdef SCALED
  // The volume was rendered smaller (a budgeted frame): the outlines' texel under this pixel.
  ivec2 p = ivec2(v_uv * vec2(textureSize(u_accumulated, 0)));
#else
  ivec2 p = ivec2(gl_FragCoord.xy);
#endif
#ifdef OUTLINES
  bool inside = all(greaterThanEqual(p, u_outline_rect.xy)) && all(lessThan(p, u_outline_rect.zw));
  float stamp = inside ? texelFetch(u_dilated, p, 0).g : -1.0;
  float difference = abs(texelFetch(u_blurred, p, 0).r - texelFetch(u_membership, p, 0).r);
  if (stamp > 0.0 && difference > 1.0 / 255.0) {
    int band = min(int((1.0 - stamp) * float(u_band_count)), u_band_count - 1);
    o_colour = vec4(texelFetch(u_bands, band, 0).rgb, 1.0);
    return;
  }
#endif
#ifdef SCALED
  vec4 volume = texture(u_accumulated, v_uv);
#else
  vec4 volume = texelFetch(u_accumulated, p, 0);
#endif
  o_colour = vec4(volume.rgb + (1.0 - volume.a) * u_background, 1.0);
}
