// Samples the reconstruction at the fragment, classifies it with the transfer function and
// corrects its opacity for the path length through the slab (docs/rendering.md). Output is
// premultiplied; the framebuffer blends front to back (under operator).
// The renderer compiles in only what the frame's hexahedra need (llvmpipe runs untaken
// branches): MIXED_FACES where a pair joins faces of different geometry, size or valid
// extent, FAN_FACES and CARTESIAN_FACES for the pixel mappings that occur.
in vec4 g_planes;
in float g_w;
flat in ivec4 g_info;
flat in vec4 g_tile;
flat in vec4 g_older_geometry;
flat in vec4 g_older_valid;
flat in ivec4 g_older_kind;
#ifdef MIXED_FACES
flat in vec4 g_newer_geometry;
flat in vec4 g_newer_valid;
flat in ivec4 g_newer_kind;
#endif

// n + 1 layers; the parity layer n duplicates layer 0.
layout(binding = ECHOSLICE_VOLUME_UNIT) uniform sampler3D u_volume;
// RGBA at intensities i / (size − 1).
layout(binding = ECHOSLICE_TRANSFER_UNIT) uniform sampler1D u_transfer;
// The frame's values: SliceFrame (common.glsl).

layout(location = 0) out vec4 o_colour;

#ifdef OUTLINES
// Temporal outlines (docs/rendering.md): membership (the sample reaches the threshold,
// whatever the transfer function makes of it) and its recency, blended with MAX.
flat in vec2 g_ages;
layout(location = 2) out vec2 o_member;  // 1, T for members; 0, −1 else
#endif

#ifdef SEABED
// Per (column, layer), the row coordinate where the scan's seabed begins (ScanStoreGL).
layout(binding = ECHOSLICE_SEABED_UNIT) uniform sampler2D u_seabed;
// The seabed preset: sand from dark to light as the echo strengthens.
const vec3 kSeabedDark = vec3(0.30, 0.24, 0.17);
const vec3 kSeabedLight = vec3(0.86, 0.78, 0.62);

// Where the seabed begins under a pixel: the shallowest start of the two columns and two
// layers around it (one textureGather at the edge between layer r and r + 1, when the
// layers are neighbours as unskipped pairs are), so that no sample that filtering mixes from
// a seabed texel counts as water.
float seabed_begins(float column, int older_r, int newer_r) {
  float x = column / u_texture_size.x;
  vec4 around = textureGather(u_seabed, vec2(x, (float(older_r) + 1.0) / u_texture_size.z));
  float begins = min(min(around.x, around.y), min(around.z, around.w));
  if (newer_r != older_r + 1) {
    around = textureGather(u_seabed, vec2(x, (float(newer_r) + 1.0) / u_texture_size.z));
    begins = min(begins, min(min(around.x, around.y), min(around.z, around.w)));
  }
  return begins;
}

// 1 where the (unclamped) pixels of a point on the pair's faces lie in the seabed, else 0.
float seabed_of(vec2 older_pixel, vec2 newer_pixel, int older_r, int newer_r) {
  float begins = seabed_begins(older_pixel.x, older_r, newer_r);
  return max(older_pixel.y, newer_pixel.y) >= begins ? 1.0 : 0.0;
}
#endif

#ifdef SHADOWS
// Multidirectional occlusion shading (docs/rendering.md, "Shading"): B = G_ε * O of the
// previous step on the light-aligned occlusion grid; λ = 1 / (1 + B), S = 1 − λ.
flat in float g_depth;
// B, bilinear, zero beyond its edges; S → shadow colour, blend.
layout(binding = ECHOSLICE_OCCLUSION_UNIT) uniform sampler2D u_occlusion;
layout(binding = ECHOSLICE_SHADOW_TRANSFER_UNIT) uniform sampler1D u_shadow_transfer;
layout(location = 1) out float o_alpha;  // this step's opacity, summed into O
const float kShadowSize = 256.0;
#endif

const float kTransferSize = 1024.0;

// Continuous pixel coordinates (column, row; centres at +0.5) of a plane point in a layer,
// clamped half a pixel inside the valid rectangle so filtering never reads outside it.
bool pixel_of(vec4 geometry, vec4 valid, ivec4 kind, vec2 plane, out vec2 pixel,
              out vec2 unclamped) {
  vec2 size = vec2(kind.yz);
#if defined(FAN_FACES) && defined(CARTESIAN_FACES)
  bool fan = kind.x != 0;
#elif defined(FAN_FACES)
  const bool fan = true;
#else
  const bool fan = false;
#endif
  if (fan) {
    float phi = atan(plane.x, plane.y);  // φ from +y towards +x
    float rho = length(plane);
    pixel = vec2((phi - geometry.x) / (geometry.y - geometry.x),
                 (rho - geometry.z) / (geometry.w - geometry.z)) * size;
  } else {
    pixel = (plane - geometry.zw) / geometry.xy;
  }
  unclamped = pixel;
  if (any(lessThan(pixel, valid.xy)) || any(greaterThan(pixel, valid.zw))) return false;
  pixel = clamp(pixel, valid.xy + 0.5, valid.zw - 0.5);
  return true;
}

// Whether the hexahedron's tile owns the point whose older-face pixel is `pixel`: tiles
// partition the pixels, while their proxy rectangles overlap.
bool owned(vec4 tile, vec2 pixel) {
  return all(greaterThanEqual(pixel, tile.xy)) && all(lessThan(pixel, tile.zw));
}

float tap(vec2 pixel, float r) {
  return texture(u_volume, vec3(pixel / u_texture_size.xy, (r + 0.5) / u_texture_size.z)).r;
}

void main() {
  ivec4 info = g_info;
  vec4 tile = g_tile;
  int older_r = info.x;
  int newer_r = info.y;
  float value;
  float seabed = 0.0;  // 1 in the seabed
#ifdef MIXED_FACES
  if (info.z == 0) {
    // Faces of different geometry or size: each sampled in its own coordinates, then mixed.
    vec2 older_pixel, newer_pixel, unclamped, newer_unclamped;
    if (!pixel_of(g_older_geometry, g_older_valid, g_older_kind, g_planes.xy, older_pixel,
                  unclamped) ||
        !owned(tile, unclamped) ||
        !pixel_of(g_newer_geometry, g_newer_valid, g_newer_kind, g_planes.zw, newer_pixel,
                  newer_unclamped)) {
      discard;
    }
    value = mix(tap(older_pixel, float(older_r)), tap(newer_pixel, float(newer_r)), g_w);
#ifdef SEABED
    seabed = seabed_of(unclamped, newer_unclamped, older_r, newer_r);
#endif
  } else
#endif
  {
    // Alike layers: one trilinear tap, interpolating r across the pair (and any skipped
    // layers between its faces) in hardware.
    vec2 pixel, unclamped;
    if (!pixel_of(g_older_geometry, g_older_valid, g_older_kind, mix(g_planes.xy, g_planes.zw, g_w),
                  pixel, unclamped) ||
        !owned(tile, unclamped)) {
      discard;
    }
    float r = mix(float(older_r), float(newer_r), g_w);
    value = tap(pixel, r);
#ifdef SEABED
    seabed = seabed_of(unclamped, unclamped, older_r, newer_r);
#endif
  }
  vec4 classified =
      texture(u_transfer, (clamp(value, 0.0, 1.0) * (kTransferSize - 1.0) + 0.5) / kTransferSize);
#ifdef SEABED
  if (seabed > 0.5) {
    if (u_seabed_style == 0) {
      classified.rgb = mix(kSeabedDark, kSeabedLight, clamp(classified.a * 4.0, 0.0, 1.0));
    } else if (u_seabed_style == 2) {
      classified.a = 0.0;
    }
  }
#endif
  // The ray crosses the slab between planes over spacing / cos θ = spacing · |p| / |p_z|,
  // which follows from the pixel's direction (docs/rendering.md, Camera).
  vec2 ndc = gl_FragCoord.xy / u_viewport * 2.0 - 1.0;
  float slant = u_perspective ? length(vec3(ndc * u_tan_half_fov, 1.0)) : 1.0;
  float alpha = 1.0 - pow(max(1.0 - classified.a, 0.0), u_spacing_ratio * slant);
#ifdef OUTLINES
  bool member = value >= u_threshold && seabed < 0.5;
  float age = mix(g_ages.x, g_ages.y, g_w);
  o_member = member ? vec2(1.0, clamp(1.0 - age / u_outline_window, 0.0, 1.0)) : vec2(0.0, -1.0);
  if (alpha <= 0.0 && !u_overwrite && !member) discard;
#else
  if (alpha <= 0.0 && !u_overwrite) discard;
#endif
  vec3 colour = classified.rgb;
#ifdef SHADOWS
  // The fragment's light ray on the occlusion grid (the grid drifts with the light).
  float pixels_per_metre = u_perspective ? u_focal_px / g_depth : u_focal_px;
  vec2 lateral = (gl_FragCoord.xy - u_frame_centre) / pixels_per_metre;
  float s = u_traversal_sign * g_depth;
  vec2 grid = (lateral + (s - u_reference_s) * u_drift - u_grid_origin) / u_grid_texel;
  float blurred = texture(u_occlusion, grid / u_grid_size).r;
  float shadowiness = blurred / (1.0 + blurred);
  vec4 shadow =
      texture(u_shadow_transfer, (shadowiness * (kShadowSize - 1.0) + 0.5) / kShadowSize);
  colour = mix(colour, shadow.rgb, shadow.a);
  o_alpha = alpha;
#endif
  o_colour = vec4(colour * alpha, alpha);
}
