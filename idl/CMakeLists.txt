# DDS message types: fastddsgen turns each idl/*.idl into C++ at build time (never committed).
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(ANS_IDL_FILES step control weights rollout)
set(ANS_IDL_OUT ${PROJECT_BINARY_DIR}/generated/idl)
file(MAKE_DIRECTORY ${ANS_IDL_OUT})

set(ANS_IDL_SOURCES)
foreach(name IN LISTS ANS_IDL_FILES)
  set(outputs
    ${ANS_IDL_OUT}/${name}.h ${ANS_IDL_OUT}/${name}.cxx
    ${ANS_IDL_OUT}/${name}PubSubTypes.h ${ANS_IDL_OUT}/${name}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ANS_IDL_OUT}
    # Through a check of its four files (cmake/fastddsgen.cmake): fastddsgen can exit 0 having written only two.
    COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${FASTDDSGEN} -DIDL=${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl
      -DOUT=${ANS_IDL_OUT} -DNAME=${name} -P ${PROJECT_SOURCE_DIR}/cmake/fastddsgen.cmake
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl ${PROJECT_SOURCE_DIR}/cmake/fastddsgen.cmake
    COMMENT "fastddsgen ${name}.idl"
    VERBATIM)
  list(APPEND ANS_IDL_SOURCES ${ANS_IDL_OUT}/${name}.cxx ${ANS_IDL_OUT}/${name}PubSubTypes.cxx)
endforeach()

# Generated code: compiled without our warning flags (it is not ours to fix).
add_library(ans_idl STATIC ${ANS_IDL_SOURCES})
target_include_directories(ans_idl PUBLIC ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(ans_idl PUBLIC fastrtps fastcdr)
