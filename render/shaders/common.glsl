// Declarations shared by the slicing shaders (prepended to each stage after #version and
// the variant #defines).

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

layout(std430, binding = 0) readonly buffer Hexahedra { Hexahedron hexahedra[]; };
layout(std430, binding = 1) readonly buffer Layers { Layer layers[]; };
