// One point per (hexahedron, plane) pair that may intersect, from the frame's work list:
// plane-major (front plane first), newest hexahedron first within a plane, so draw order
// is compositing order. The geometry shader does the work.
layout(std430, binding = ECHOSLICE_WORK_LIST_BINDING) readonly buffer WorkList { uvec2 work[]; };  // hexahedron, plane

flat out int v_hexahedron;
flat out int v_plane;

void main() {
  uvec2 item = work[gl_VertexID];
  v_hexahedron = int(item.x);
  v_plane = int(item.y);
  gl_Position = vec4(0.0);
}
