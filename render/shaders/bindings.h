// Binding points and texture units the renderer's C++ and its shaders share: this file is
// included by the C++ (render/src) and prepended to every shader stage, after #version and
// the variant's #defines (shader_program.cpp, cmake/validate_shaders.cmake). Only #define
// lines and // comments, which both languages read alike.
#define ECHOSLICE_HEXAHEDRA_BINDING 0    // SSBO Hexahedra (common.glsl)
#define ECHOSLICE_LAYERS_BINDING 1       // SSBO Layers (common.glsl)
#define ECHOSLICE_WORK_LIST_BINDING 2    // SSBO WorkList (slice.vert)
#define ECHOSLICE_SLICE_FRAME_BINDING 3  // UBO SliceFrame (common.glsl, volume/slice_frame.hpp)
#define ECHOSLICE_VOLUME_UNIT 0           // the scans' 3D texture
#define ECHOSLICE_TRANSFER_UNIT 1         // the transfer function's table
#define ECHOSLICE_OCCLUSION_UNIT 2        // B, the blurred occlusion grid
#define ECHOSLICE_SHADOW_TRANSFER_UNIT 3  // the shadow colour table
#define ECHOSLICE_SEABED_UNIT 4           // where each scan column's seabed begins
