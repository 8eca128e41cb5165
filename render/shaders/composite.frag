// The accumulated (premultiplied) volume over the straight-colour background.
in vec2 v_uv;
uniform sampler2D u_accumulated;
uniform vec3 u_background;
layout(location = 0) out vec4 o_colour;

void main() {
  vec4 volume = texelFetch(u_accumulated, ivec2(gl_FragCoord.xy), 0);
  o_colour = vec4(volume.rgb + (1.0 - volume.a) * u_background, 1.0);
}
