# Checks every shader program echoslice builds, in every variant, with glslangValidator
# (Debian glslang-tools) at build time: a shader that does not compile or link fails the
# build instead of the first frame that needs it. Each stage is composed as
# render/src/gl/shader_program.cpp composes it: #version, the variant's #defines,
# bindings.h, common.glsl, then the file. The programs and their variants are those of
# render/src/volume/volume_renderer.cpp (SliceVariant: every combination of its five features).
# Run as: cmake -DVALIDATOR=… -DSHADER_DIR=… -DOUTPUT_DIR=… -DSTAMP=… -P validate_shaders.cmake
cmake_minimum_required(VERSION 3.25)
file(READ "${SHADER_DIR}/bindings.h" bindings)
file(READ "${SHADER_DIR}/common.glsl" common)
set(checked 0)

function(check_program name defines)
  set(header "#version 450 core\n")
  foreach(define IN LISTS defines)
    string(APPEND header "#define ${define}\n")
  endforeach()
  string(REPLACE ";" "+" tag "${defines}")
  if(tag STREQUAL "")
    set(tag "plain")
  endif()
  set(files "")
  foreach(stage IN LISTS ARGN)
    file(READ "${SHADER_DIR}/${stage}" body)
    set(composed "${OUTPUT_DIR}/${name}/${tag}/${stage}")
    file(WRITE "${composed}" "${header}${bindings}\n${common}\n#line 1\n${body}")
    list(APPEND files "${composed}")
  endforeach()
  execute_process(COMMAND "${VALIDATOR}" -l ${files}
                  RESULT_VARIABLE status OUTPUT_VARIABLE log ERROR_VARIABLE log)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "render/shaders: program ${name} [${tag}] (${ARGN}) does not validate:\n${log}")
  endif()
  math(EXPR count "${checked} + 1")
  set(checked ${count} PARENT_SCOPE)
endfunction()

# The slice program: 2^5 variants.
set(features SHADOWS OUTLINES MIXED_FACES FAN_FACES CARTESIAN_FACES)
foreach(index RANGE 31)
  set(defines SLICE)
  set(bit 0)
  foreach(feature IN LISTS features)
    math(EXPR selected "(${index} >> ${bit}) & 1")
    if(selected EQUAL 1)
      list(APPEND defines ${feature})
    endif()
    math(EXPR bit "${bit} + 1")
  endforeach()
  check_program(slice "${defines}" slice.vert slice.geom slice.frag)
endforeach()

# Full-screen image passes and the floor.
check_program(composite "" fullscreen.vert composite.frag)
check_program(composite "OUTLINES" fullscreen.vert composite.frag)
check_program(floor "" floor.vert floor.frag)
check_program(occlusion_blur "" fullscreen.vert occlusion_blur.frag)
check_program(occlusion_blur "STENCIL" fullscreen.vert occlusion_blur.frag)
check_program(occlusion_accumulate "" fullscreen.vert occlusion_accumulate.frag)
check_program(outline_dilate "" fullscreen.vert outline_dilate.frag)
check_program(outline_dilate "ROWS" fullscreen.vert outline_dilate.frag)
check_program(outline_blur "" fullscreen.vert outline_blur.frag)
check_program(outline_blur "HORIZONTAL" fullscreen.vert outline_blur.frag)

file(WRITE "${STAMP}" "${checked} programs validated\n")
message(STATUS "glslangValidator: ${checked} shader programs valid")
