# Script-driven tests: the ferro CLI's output opened by ParaView itself (pvbatch).
find_program(FERRO_PVBATCH pvbatch)
find_program(FERRO_XVFB_RUN xvfb-run)

if(FERRO_PVBATCH AND FERRO_XVFB_RUN)
  add_test(NAME paraview_loads_output
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/paraview_loads.sh $<TARGET_FILE:ferro>
      ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/paraview_loads_output ${FERRO_PVBATCH}
      ${FERRO_XVFB_RUN})
  set_tests_properties(paraview_loads_output PROPERTIES LABELS "unit" TIMEOUT 600
    SKIP_RETURN_CODE 77)
  # A magnet case: H, M, force arrays on the particles and the field lines (.pvd of polylines).
  add_test(NAME paraview_loads_magnets
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/paraview_loads.sh $<TARGET_FILE:ferro>
      ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/paraview_loads_magnets ${FERRO_PVBATCH}
      ${FERRO_XVFB_RUN})
  set_tests_properties(paraview_loads_magnets PROPERTIES LABELS "unit" TIMEOUT 600
    SKIP_RETURN_CODE 77 ENVIRONMENT
    "FERRO_PV_CASE=${CMAKE_SOURCE_DIR}/cases/magnet_below.toml;FERRO_PV_SET=fluid.spacing=0.003 time.end=0.01 magnetics.solver=none;FERRO_PV_ARRAYS=H,M,magnetic_force;FERRO_PV_LINES=1")
  # scripts/render.py: its refusals, and a run rendered to frames and an mp4 (ffmpeg).
  add_test(NAME render_movie
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render_movie.sh $<TARGET_FILE:ferro>
      ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/render_movie ${FERRO_PVBATCH}
      ${FERRO_XVFB_RUN})
  set_tests_properties(render_movie PROPERTIES LABELS "unit" TIMEOUT 300 SKIP_RETURN_CODE 77)
else()
  message(STATUS "ferro: pvbatch or xvfb-run not found: test paraview_loads_output is skipped")
  add_test(NAME paraview_loads_output
    COMMAND sh -c "echo 'pvbatch or xvfb-run not found at configure time: skipped'; exit 77")
  set_tests_properties(paraview_loads_output PROPERTIES LABELS "unit" SKIP_RETURN_CODE 77)
endif()

# Polyline (.vtp, .vtu) and image (.vti, .pvd of .vti) output opened by ParaView. The gtest
# ParaViewInputs.LinesAndImages (tests/test_vtk_io.cpp) writes the files (fixture); pvbatch runs
# tests/cli/pv_load_lines.py on them. The line lengths, dims and arrays below are that test's:
# change them together.
set(FERRO_PV_LINES_DIR ${CMAKE_CURRENT_BINARY_DIR}/paraview_loads_lines)
add_test(NAME paraview_lines_inputs
  COMMAND ${CMAKE_COMMAND} -E env FERRO_PV_LINES_DIR=${FERRO_PV_LINES_DIR}
    $<TARGET_FILE:ferro_tests> --gtest_filter=ParaViewInputs.LinesAndImages)
set_tests_properties(paraview_lines_inputs PROPERTIES LABELS "unit" TIMEOUT 120
  FIXTURES_SETUP ferro_pv_lines)
if(FERRO_PVBATCH AND FERRO_XVFB_RUN)
  # One X server for all files; random start display, -noreset and one retry after a crash (not
  # after a failed check, exit 1): see paraview_loads.sh.
  add_test(NAME paraview_loads_lines
    COMMAND bash -c [=[
      xvfb_run=$1 pvbatch=$2 script=$3 dir=$4
      run() {
        "$xvfb_run" -a -n $((100 + RANDOM % 800)) -s "-screen 0 1280x720x24 -noreset" \
          "$pvbatch" "$script" "$dir"/lines_vtk.vtp "$dir"/lines_vtk.vtu \
          "$dir"/lines_builtin.vtp "$dir"/lines_builtin.vtu "$dir"/image_vtk.vti \
          "$dir"/image_builtin.vti "$dir"/field.pvd --line-lengths 0,7,1,0,12,2,18,0 \
          --line-arrays density,velocity,id --dims 6,5,4 --image-arrays B,B_magnitude,index,position \
          --coords-array position
      }
      rc=0
      run || rc=$?
      if ((rc > 1)); then
        echo "paraview_loads_lines: pvbatch crashed (exit $rc), retrying once"
        rc=0
        run || rc=$?
      fi
      exit $rc
    ]=] paraview_loads_lines ${FERRO_XVFB_RUN} ${FERRO_PVBATCH}
      ${CMAKE_CURRENT_SOURCE_DIR}/pv_load_lines.py ${FERRO_PV_LINES_DIR})
  set_tests_properties(paraview_loads_lines PROPERTIES LABELS "unit" TIMEOUT 300
    FIXTURES_REQUIRED ferro_pv_lines)
else()
  add_test(NAME paraview_loads_lines
    COMMAND sh -c "echo 'pvbatch or xvfb-run not found at configure time: skipped'; exit 77")
  set_tests_properties(paraview_loads_lines PROPERTIES LABELS "unit" SKIP_RETURN_CODE 77)
endif()

# `mpirun -np N ferro run` (issue 19): a bad case, a 3-rank run resumed on 2 ranks, bench refused.
if(FERRO_MPI)
  add_test(NAME mpi_run_resume
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_run.sh $<TARGET_FILE:ferro> ${CMAKE_SOURCE_DIR}
      ${CMAKE_CURRENT_BINARY_DIR}/mpi_run_resume ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi_run_resume PROPERTIES LABELS "unit;mpi" TIMEOUT 600 PROCESSORS 3)
endif()
