# Runs fastddsgen on one IDL (cmake -P, from idl/CMakeLists.txt) and checks that it wrote all four files.
# fastddsgen was seen to exit 0 having written only the type files (name.h/.cxx, no PubSubTypes) while two builds ran
# it at once on one machine; the files are removed first, so a stale one cannot pass the check, and it is tried again.
# -D FASTDDSGEN=... -D IDL=... -D OUT=... -D NAME=...
set(files ${NAME}.h ${NAME}.cxx ${NAME}PubSubTypes.h ${NAME}PubSubTypes.cxx)
foreach(attempt RANGE 1 3)
  foreach(f IN LISTS files)
    file(REMOVE ${OUT}/${f})
  endforeach()
  execute_process(COMMAND ${FASTDDSGEN} -replace -d ${OUT} ${IDL}
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(missing "")
  foreach(f IN LISTS files)
    if(NOT EXISTS ${OUT}/${f})
      list(APPEND missing ${f})
    endif()
  endforeach()
  if(rc EQUAL 0 AND NOT missing)
    return()
  endif()
  message(WARNING "fastddsgen ${IDL} (attempt ${attempt} of 3): exit status ${rc}, missing: ${missing}\n${out}${err}")
endforeach()
message(FATAL_ERROR "fastddsgen ${IDL}: no complete output in ${OUT} after 3 attempts (missing: ${missing})")
