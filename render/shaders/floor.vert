// Benchmark floor: plane gl_InstanceID as one screen-aligned quad of the given NDC extent.
uniform vec2 u_half_extent;  // NDC half width and height of the quad
uniform int u_plane_count;
out vec3 v_texture;

void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1)) * 2.0 - 1.0;
  float depth_ndc = 1.0 - 2.0 * float(gl_InstanceID + 1) / float(u_plane_count + 1);
  v_texture = vec3(corner * 0.5 + 0.5, (float(gl_InstanceID) + 0.5) / float(u_plane_count));
  gl_Position = vec4(corner * u_half_extent, depth_ndc, 1.0);
}
