# dmu_idl_library(<target> <alias> IDL <file>...)
# Runs fastddsgen on each IDL file at build time and compiles the generated type and
# PubSubType sources into a static library. Generated code lives in the build tree only.
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)
set(DMU_FASTDDSGEN_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/DmuFastddsgen.cmake)

function(dmu_idl_library target alias)
  cmake_parse_arguments(ARG "" "" "IDL" ${ARGN})
  set(out_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
  set(sources)
  set(headers)
  foreach(idl IN LISTS ARG_IDL)
    get_filename_component(idl_abs ${idl} ABSOLUTE)
    get_filename_component(stem ${idl} NAME_WE)
    set(gen ${out_dir}/${stem}.cxx ${out_dir}/${stem}PubSubTypes.cxx)
    set(genh ${out_dir}/${stem}.h ${out_dir}/${stem}PubSubTypes.h)
    add_custom_command(
      OUTPUT ${gen} ${genh}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
      COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${FASTDDSGEN_EXECUTABLE} -DIDL=${idl_abs}
              -DOUT_DIR=${out_dir} "-DOUTPUTS=${gen};${genh}" -P ${DMU_FASTDDSGEN_SCRIPT}
      DEPENDS ${idl_abs} ${DMU_FASTDDSGEN_SCRIPT}
      COMMENT "fastddsgen ${stem}.idl"
      VERBATIM)
    list(APPEND sources ${gen})
    list(APPEND headers ${genh})
  endforeach()
  add_library(${target} STATIC ${sources} ${headers})
  add_library(${alias} ALIAS ${target})
  target_include_directories(${target} SYSTEM PUBLIC $<BUILD_INTERFACE:${out_dir}>)
  target_link_libraries(${target} PUBLIC fastrtps fastcdr)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
