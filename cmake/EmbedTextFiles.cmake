# echoslice_embed_text_files(TARGET FUNCTION NAME FILES file...): adds to TARGET a generated
# source defining `std::string_view NAMESPACE::NAME(std::string_view file_name)` (NAMESPACE
# defaults to echoslice::daemon::detail) with the files' texts (cmake/embed_text_files.cmake), regenerated when a file changes.
function(echoslice_embed_text_files target)
  cmake_parse_arguments(EMBED "" "FUNCTION;NAMESPACE" "FILES" ${ARGN})
  if(NOT EMBED_NAMESPACE)
    set(EMBED_NAMESPACE echoslice::daemon::detail)
  endif()
  set(output ${CMAKE_CURRENT_BINARY_DIR}/embedded_${EMBED_FUNCTION}.cpp)
  string(REPLACE ";" "|" file_list "${EMBED_FILES}")
  add_custom_command(OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} "-DFILES=${file_list}" -DOUTPUT=${output}
            -DNAMESPACE=${EMBED_NAMESPACE} -DFUNCTION=${EMBED_FUNCTION}
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_text_files.cmake
    DEPENDS ${EMBED_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_text_files.cmake
    COMMENT "Embedding ${EMBED_FUNCTION}"
    VERBATIM)
  target_sources(${target} PRIVATE ${output})
endfunction()
