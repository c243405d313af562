# cmake -DFASTDDSGEN=... -DIDL=... -DOUT_DIR=... -DOUTPUTS="a;b;..." -P DmuFastddsgen.cmake
# Runs fastddsgen and checks that it wrote every file the build expects. Under load (three
# builds at once on two cores) it once exited 0 having written the type files but not the
# PubSubTypes ones ("Generating TopicDataTypes files..." missing from its output; cause not
# found): such a run is repeated, at most three times, and then the build fails naming the file.
foreach(attempt RANGE 1 3)
  file(REMOVE ${OUTPUTS})  # what a run leaves is its own, not an earlier run's
  execute_process(COMMAND ${FASTDDSGEN} -replace -d ${OUT_DIR} ${IDL} RESULT_VARIABLE code)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "fastddsgen failed on ${IDL} (exit ${code})")
  endif()
  set(missing "")
  foreach(file IN LISTS OUTPUTS)
    if(NOT EXISTS ${file})
      list(APPEND missing ${file})
    endif()
  endforeach()
  if(NOT missing)
    return()
  endif()
  message(WARNING "fastddsgen exited 0 on ${IDL} without writing ${missing} (attempt ${attempt} of 3)")
endforeach()
message(FATAL_ERROR "fastddsgen did not write ${missing} for ${IDL} in three runs")
