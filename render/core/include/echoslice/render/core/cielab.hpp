#pragma once
// CIELAB ↔ sRGB for shadow colours (Paper B, B.3): CIELAB relative to D50 with
// XYZ_ref = (96.4212, 100.0, 82.5188), sRGB (IEC 61966-2-1) adapted from D65 to D50 with the
// Bradford transform, as Adobe Photoshop's Lab mode does. RGB components are the encoded
// (gamma) values in [0, 1] that the renderer composites as given.

#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace echoslice::render {

glm::dvec3 srgb_to_lab(const glm::dvec3& rgb);
// Out-of-gamut colours are clamped to [0, 1] per component.
glm::dvec3 lab_to_srgb(const glm::dvec3& lab);

// Paper B, Fig. 4: shadow colours S_t on the arc of constant CIELAB distance `radius` from
// the object colour O, in the plane of L* and the hue direction (a*, b*): S_0 = O − (radius,
// 0, 0) (a pure darkening), S_{count−1} as light as O and fully chromatic, equal luminance
// steps between; t may be fractional (S_1.5 lies between S_1 and S_2 on the arc).
glm::dvec3 shadow_palette_colour(const glm::dvec3& object_lab, double radius, glm::dvec2 hue_ab,
                                 double t, int count = 6);
std::vector<glm::dvec3> shadow_palette(const glm::dvec3& object_lab, double radius,
                                       glm::dvec2 hue_ab, int count = 6);

}  // namespace echoslice::render
