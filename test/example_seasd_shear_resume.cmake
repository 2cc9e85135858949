# ctest script: seasd_shear run in one piece and in two (stopped by --steps, continued by
# --resume yes) must write byte-identical stress, displacement and trajectory files; a resume
# with other physics options must be refused, naming them.
#   cmake -DPROGRAM=<seasd_shear> -DWORK=<scratch folder> -P example_seasd_shear_resume.cmake
set(options --particles 100 --model nf --output-every 1 --checkpoint-every 4 --log-level warning)
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/whole ${WORK}/pieces)
function(run folder)
  execute_process(COMMAND ${PROGRAM} ${options} ${ARGN} WORKING_DIRECTORY ${WORK}/${folder}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(rc ${rc} PARENT_SCOPE)
  set(err "${err}" PARENT_SCOPE)
endfunction()
run(whole --steps 12 --peclet 10)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "seasd_shear --steps 12 failed (${rc}): ${err}")
endif()
run(pieces --steps 6 --peclet 10)
run(pieces --steps 12 --peclet 10 --resume yes)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "seasd_shear --resume yes failed (${rc}): ${err}")
endif()
foreach(file seasd_shear_stress.dat seasd_shear_msd.dat seasd_shear.xyz)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${WORK}/whole/${file} ${WORK}/pieces/${file}
                  RESULT_VARIABLE differ)
  if(differ)
    message(FATAL_ERROR "${file} of the resumed run differs from the uninterrupted run's")
  endif()
endforeach()
file(READ ${WORK}/whole/seasd_shear.xyz frames)
string(REGEX MATCHALL "Lattice=" frames "${frames}")
list(LENGTH frames count)
if(NOT count EQUAL 1)  # a frame every 10 steps: step 10, written by the resumed piece
  message(FATAL_ERROR "the trajectory has ${count} frames, expected 1")
endif()
run(pieces --steps 14 --resume yes --peclet 20)
if(rc EQUAL 0 OR NOT err MATCHES "was written with")
  message(FATAL_ERROR "a resume with another Peclet number was not refused (${rc}): ${err}")
endif()
