// Benchmark floor: one texture tap per fragment, blended like the slices.
in vec3 v_texture;
uniform sampler3D u_volume;
layout(location = 0) out vec4 o_colour;

void main() {
  float value = texture(u_volume, v_texture).r;
  o_colour = vec4(vec3(value), 1.0) * 0.01;
}
