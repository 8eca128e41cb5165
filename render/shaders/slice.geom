// Paper D, eqs. 1–2: the polygon where view-aligned plane v_plane cuts the hexahedron. All
// 12 edges are cut; points on the plane count once; the points are ordered by angle around
// their middle (the side faces of a hexahedron are not planar, so fixed edge tables could
// misorder them) and emitted as a triangle strip.
layout(points) in;
layout(triangle_strip, max_vertices = 12) out;

flat in int v_hexahedron[];
flat in int v_plane[];

// The frame's values: SliceFrame (common.glsl).

out vec4 g_planes;  // the point on the older (xy) and newer (zw) faces, plane coordinates
out float g_w;      // 0 on the older face, 1 on the newer
flat out float g_depth;  // the plane's eye-space distance
flat out vec2 g_ages;    // seconds before the newest scan: older face, newer face
// Per-polygon constants, read here once rather than per fragment.
flat out ivec4 g_info;
flat out vec4 g_tile;
flat out vec4 g_older_geometry;
flat out vec4 g_older_valid;
flat out ivec4 g_older_kind;
#ifdef MIXED_FACES
flat out vec4 g_newer_geometry;
flat out vec4 g_newer_valid;
flat out ivec4 g_newer_kind;
#endif


const int kEdges[24] = int[](0, 1, 1, 2, 2, 3, 3, 0, 4, 5, 5, 6, 6, 7, 7, 4, 0, 4, 1, 5, 2, 6, 3, 7);

void main() {
  Hexahedron h = hexahedra[v_hexahedron[0]];
  float depth = u_first_depth + float(v_plane[0]) * u_spacing;
  vec4 depth_row = vec4(u_view[0][2], u_view[1][2], u_view[2][2], u_view[3][2]);

  float d[8];
  float lo = 1e30, hi = -1e30, extent = 0.0;
  for (int i = 0; i < 8; ++i) {
    d[i] = -dot(depth_row, vec4(h.corner[i].xyz, 1.0)) - depth;
    lo = min(lo, d[i]);
    hi = max(hi, d[i]);
  }
  if (lo > 0.0 || hi < 0.0) return;
  float epsilon = 1e-6 * max(hi - lo, 1e-3);

  vec3 position[12];
  vec4 planes[12];
  float w[12];
  int count = 0;
  for (int i = 0; i < 8; ++i) {
    if (abs(d[i]) <= epsilon) {
      position[count] = h.corner[i].xyz;
      planes[count] = h.plane[i & 3];
      w[count] = i < 4 ? 0.0 : 1.0;
      ++count;
    }
  }
  for (int e = 0; e < 12; ++e) {
    int a = kEdges[2 * e];
    int b = kEdges[2 * e + 1];
    if (abs(d[a]) <= epsilon || abs(d[b]) <= epsilon || (d[a] > 0.0) == (d[b] > 0.0)) continue;
    float t = d[a] / (d[a] - d[b]);
    vec3 p = mix(h.corner[a].xyz, h.corner[b].xyz, t);
    // A prism's collapsed face gives the same point twice: keep one.
    bool seen = false;
    for (int k = 0; k < count; ++k) seen = seen || distance(position[k], p) <= epsilon;
    if (seen || count == 12) continue;
    position[count] = p;
    planes[count] = mix(h.plane[a & 3], h.plane[b & 3], t);
    w[count] = mix(a < 4 ? 0.0 : 1.0, b < 4 ? 0.0 : 1.0, t);
    ++count;
  }
  if (count < 3) return;

  // The convex hull of the points (Andrew's monotone chain) in eye-space x and y, where
  // the plane is z = const: robust where a sliver's points are nearly collinear, and the
  // section itself for convex hexahedra (reconstruction/plane_slicing.hpp does the same).
  vec2 xy[12];
  int order[12];
  for (int k = 0; k < count; ++k) {
    xy[k] = (u_view * vec4(position[k], 1.0)).xy;
    order[k] = k;
  }
  for (int i = 1; i < count; ++i) {  // insertion sort by x, then y: at most 12 points
    int key = order[i];
    int j = i - 1;
    while (j >= 0 && (xy[order[j]].x > xy[key].x ||
                      (xy[order[j]].x == xy[key].x && xy[order[j]].y > xy[key].y))) {
      order[j + 1] = order[j];
      --j;
    }
    order[j + 1] = key;
  }
  int hull[24];
  int size = 0;
  for (int pass = 0; pass < 2; ++pass) {
    int start = size;
    for (int n = 0; n < count; ++n) {
      int k = pass == 0 ? order[n] : order[count - 1 - n];
      while (size >= start + 2) {
        vec2 o = xy[hull[size - 2]];
        vec2 a = xy[hull[size - 1]];
        vec2 b = xy[k];
        if ((a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x) > 0.0) break;
        --size;
      }
      hull[size++] = k;
    }
    --size;
  }
  if (size < 3) return;

  Layer older = layers[h.info.x % u_layers];
#ifdef MIXED_FACES
  Layer newer = layers[h.info.y % u_layers];
#endif

  // The depth value decreases in drawing order, one step per plane: with GL_LESS the first
  // (newest) polygon of a plane wins there, and every later plane passes (overwrite).
  int step = u_back_to_front ? u_plane_count - 1 - v_plane[0] : v_plane[0];
  float depth_ndc = 1.0 - 2.0 * float(step + 1) / float(u_plane_count + 1);
  // Strip order for a convex polygon: 0, 1, n−1, 2, n−2, ...
  int front = 0;
  int back = size - 1;
  for (int s = 0; s < size; ++s) {
    int k;
    if (s == 0) {
      k = 0;
    } else if ((s & 1) == 1) {
      k = ++front;
    } else {
      k = back--;
    }
    int index = hull[k];
    vec4 clip = u_view_projection * vec4(position[index], 1.0);
    clip.z = depth_ndc * clip.w;
    gl_Position = clip;
    g_planes = planes[index];
    g_w = w[index];
    g_info = h.info;
    g_depth = depth;
    g_ages = h.ages.xy;
    g_tile = h.tile;
    g_older_geometry = older.geometry;
    g_older_valid = older.valid;
    g_older_kind = older.kind;
#ifdef MIXED_FACES
    g_newer_geometry = newer.geometry;
    g_newer_valid = newer.valid;
    g_newer_kind = newer.kind;
#endif
    EmitVertex();
  }
  EndPrimitive();
}
