// One point per (hexahedron, plane): the geometry shader does the work. Instances are the
// planes front to back; within one, hexahedra come newest first (the buffer's order).
flat out int v_hexahedron;
flat out int v_plane;

void main() {
  v_hexahedron = gl_VertexID;
  v_plane = gl_InstanceID;
  gl_Position = vec4(0.0);
}
