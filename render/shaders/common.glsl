// Declarations shared by the slicing shaders (prepended to each stage after #version, the
// variant #defines and bindings.h).

// One hexahedron (reconstruction/hexahedron.hpp): corners 0–3 the older face, 4–7 the newer.
struct Hexahedron {
  vec4 corner[8];  // world position relative to the frame origin, metres
  vec4 plane[4];   // corner i's coordinates in the older (xy) and newer (zw) image planes
  ivec4 info;      // older r, newer r (layers; newer may be the parity layer n), alike, 0
  vec4 tile;       // the older face's pixels it owns: [x0, x1) × [y0, y1), open at the far edges
  vec4 ages;       // seconds before the newest scan: older face, newer face, 0, 0
};

// One layer's image geometry.
struct Layer {
  vec4 geometry;  // cartesian: spacing.xy, origin.xy; fan: angle start, stop (rad), range start, stop
  vec4 valid;     // valid pixel rectangle: x0, y0, x1, y1 (pixel edges)
  ivec4 kind;     // 0 cartesian, 1 fan; width; height; 0
};

layout(std430, binding = ECHOSLICE_HEXAHEDRA_BINDING) readonly buffer Hexahedra {
  Hexahedron hexahedra[];
};
layout(std430, binding = ECHOSLICE_LAYERS_BINDING) readonly buffer Layers { Layer layers[]; };

#ifdef SLICE
// The slice program's per-frame values, one std140 block for its three stages, written once
// a frame (render/src/volume/slice_frame.hpp mirrors it; the renderer checks the offsets
// when it builds the program). Shading's members are read only with SHADOWS, the outlines'
// only with OUTLINES.
layout(std140, binding = ECHOSLICE_SLICE_FRAME_BINDING) uniform SliceFrame {
  mat4 u_view_projection;  // frame-origin-relative world → clip
  mat4 u_view;             // frame-origin-relative world → eye
  vec3 u_texture_size;     // width, height, n + 1
  float u_first_depth;     // eye-space distance of plane 0
  vec2 u_viewport;         // width, height in pixels
  vec2 u_tan_half_fov;     // horizontal, vertical: eye-space x/−z, y/−z at the edges
  float u_spacing;         // distance between planes
  int u_plane_count;
  bool u_back_to_front;    // planes drawn far to near (a light behind the volume)
  int u_layers;            // n
  float u_spacing_ratio;   // plane spacing / transfer function reference spacing
  bool u_perspective;
  bool u_overwrite;        // a clear newest sample still hides older ones (depth write)
  float u_threshold;       // outlines: the membership threshold
  float u_outline_window;  // outlines: seconds, bands × band duration
  float u_focal_px;        // shading: perspective: pixels per metre at 1 m; else per metre
  vec2 u_frame_centre;     // shading: pixels
  vec2 u_drift;            // shading: lateral metres per metre of traversal, to the light
  vec2 u_grid_origin;      // shading: metres
  vec2 u_grid_size;        // shading: allocated texels
  float u_traversal_sign;  // shading: +1 front to back, −1 back to front
  float u_reference_s;     // shading: traversal coordinate where the grid is unsheared
  float u_grid_texel;      // shading: metres per grid texel
  int u_seabed_style;      // seabed: 0 the seabed preset, 1 as the echo, 2 hidden (SeabedStyle)
};
#endif
