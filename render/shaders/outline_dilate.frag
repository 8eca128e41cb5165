// Temporal outlines, step 2a (Paper D, D.5): the time buffer dilated into a band of
// u_radius pixels around the members — each pixel takes the stamp of the nearest member
// (Euclidean), ties to the more recent — as two exact separable passes: ROWS finds the
// nearest member along the row (its offset and stamp), COLUMNS the nearest of those.
uniform sampler2D u_input;  // ROWS: membership, stamp; COLUMNS: the rows pass's output
uniform int u_radius;
uniform ivec2 u_frame;
layout(location = 0) out vec2 o_nearest;  // ROWS: |dx|, stamp; COLUMNS: distance², stamp

const float kNone = 1e30;

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  float best = kNone;
  float stamp = -1.0;
  for (int d = -u_radius; d <= u_radius; ++d) {
#ifdef ROWS
    ivec2 q = p + ivec2(d, 0);
#else
    ivec2 q = p + ivec2(0, d);
#endif
    if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, u_frame))) continue;
    vec2 v = texelFetch(u_input, q, 0).rg;
#ifdef ROWS
    if (v.r < 0.5) continue;  // not a member
    float distance = float(d * d);
#else
    if (v.r >= kNone) continue;  // no member in that row within the band
    float distance = float(d * d) + v.r;
#endif
    if (distance < best || (distance == best && v.g > stamp)) {
      best = distance;
      stamp = v.g;
    }
  }
#ifndef ROWS
  if (best > float(u_radius * u_radius)) {  // beyond the band's disc
    best = kNone;
    stamp = -1.0;
  }
#endif
  o_nearest = vec2(best, stamp);
}
