# Every test is a GoogleTest binary run under mpiexec at the rank counts it declares.
add_library(dem_test_main STATIC test_main.cpp)
target_link_libraries(dem_test_main PUBLIC dem GTest::gtest)
dem_target_defaults(dem_test_main)

# dem_add_test(name source NP 1 2 4 [LABELS ...]): one executable, one ctest per rank count.
set(DEM_MPI_PREFLAGS --oversubscribe CACHE STRING "Flags for mpiexec in tests")
function(dem_add_test name src)
  cmake_parse_arguments(T "" "TIMEOUT" "NP;LABELS" ${ARGN})
  if(NOT T_NP)
    set(T_NP 1)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE dem_test_main)
  dem_target_defaults(${name})
  foreach(np IN LISTS T_NP)
    if(np GREATER DEM_TEST_MAX_NP)
      continue()
    endif()
    add_test(NAME ${name}.np${np}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${DEM_MPI_PREFLAGS} $<TARGET_FILE:${name}>)
    set_tests_properties(${name}.np${np} PROPERTIES PROCESSORS ${np} TIMEOUT ${T_TIMEOUT}
                         LABELS "np${np};${T_LABELS}" WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
                         ENVIRONMENT "${DEM_TEST_ENV}")
  endforeach()
endfunction()

# Open MPI as root (CI) and more ranks than cores need these.
set(DEM_TEST_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_out)
dem_add_test(test_contact_law unit/test_contact_law.cpp NP 1 LABELS physics)
dem_add_test(test_parallel comm/test_parallel.cpp NP 1 2 4 LABELS comm)
dem_add_test(test_bonds comm/test_bonds.cpp NP 1 2 4 8 LABELS comm)
dem_add_test(test_extremes comm/test_extremes.cpp NP 1 LABELS physics)
dem_add_test(test_clumps comm/test_clumps.cpp NP 1 2 4 LABELS comm)
dem_add_test(test_sleeper_faces comm/test_sleeper_faces.cpp NP 1 2 LABELS comm)
dem_add_test(test_load_case comm/test_load_case.cpp NP 1 2 4 LABELS comm)
dem_add_test(test_track comm/test_track.cpp NP 1 2 4 LABELS comm)
dem_add_test(test_periodic comm/test_periodic.cpp NP 1 2 4 LABELS comm)

dem_add_test(test_walls unit/test_walls.cpp NP 1 LABELS physics)
dem_add_test(test_bond_geometry unit/test_bond_geometry.cpp NP 1 LABELS physics)
dem_add_test(test_bond_law unit/test_bond_law.cpp NP 1 LABELS physics)
dem_add_test(test_bond_breakage unit/test_bond_breakage.cpp NP 1 LABELS physics)
dem_add_test(test_lane_kernels unit/test_lane_kernels.cpp NP 1 LABELS physics)
dem_add_test(test_rigid_rotation unit/test_rigid_rotation.cpp NP 1 LABELS physics)
dem_add_test(test_train_load unit/test_train_load.cpp NP 1 LABELS physics)
dem_add_test(test_shapes unit/test_shapes.cpp NP 1 LABELS physics)
dem_add_test(test_stone_templates unit/test_stone_templates.cpp NP 1 LABELS physics)
dem_add_test(test_gradation unit/test_gradation.cpp NP 1 LABELS physics)
dem_add_test(test_bed_insertion unit/test_bed_insertion.cpp NP 1 LABELS physics)
dem_add_test(test_neighbor_search unit/test_neighbor_search.cpp NP 1 LABELS physics)
dem_add_test(test_partition_signals unit/test_partition_signals.cpp NP 1 LABELS comm)
dem_add_test(test_decomposition unit/test_decomposition.cpp NP 1 LABELS comm)
dem_add_test(test_progress_table unit/test_progress_table.cpp NP 1 LABELS docs)
# Golden reference data: the files it compares with (and rewrites, DEM_GOLDEN_REGENERATE=1) live in golden/.
dem_add_test(test_golden unit/test_golden.cpp NP 1 LABELS physics)
dem_add_test(test_golden_bonds unit/test_golden_bonds.cpp NP 1 LABELS physics)
foreach(t test_golden test_golden_bonds)
  target_compile_definitions(${t} PRIVATE DEM_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
endforeach()
# docs/options.md's generated tables against the option table the code fills (and the option
# names in docs, inputs and scripts against it): fails on drift.
dem_add_test(test_options_doc unit/test_options_doc.cpp NP 1 LABELS docs)
target_compile_definitions(test_options_doc PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Qhull as the oracle of the hand-written convex hull (Debian libqhull-dev; only this test uses it).
find_library(QHULL_R_LIBRARY qhull_r)
find_path(QHULL_R_INCLUDE_DIR libqhull_r/qhull_ra.h)
if(QHULL_R_LIBRARY AND QHULL_R_INCLUDE_DIR)
  dem_add_test(test_convex_hull_qhull unit/test_convex_hull_qhull.cpp NP 1 LABELS physics)
  target_link_libraries(test_convex_hull_qhull PRIVATE ${QHULL_R_LIBRARY})
  target_include_directories(test_convex_hull_qhull PRIVATE ${QHULL_R_INCLUDE_DIR})
else()
  message(WARNING "libqhull_r not found (apt-get install libqhull-dev): test_convex_hull_qhull is not built")
endif()

# Every script and executable answers --help and does nothing else (issue 20 items 7, 8).
add_test(NAME tools_help COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/regression/test_tools_help.sh ${PROJECT_SOURCE_DIR}
                                 ${CMAKE_BINARY_DIR})
set_tests_properties(tools_help PROPERTIES LABELS docs TIMEOUT 300 ENVIRONMENT "${DEM_TEST_ENV};PYTHONDONTWRITEBYTECODE=1")

# The house rules on the source tree: layers only look down, file sizes (docs/ARCHITECTURE.md).
add_test(NAME layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/regression/test_layers.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(layers PROPERTIES LABELS docs)

# --- regression scripts ---
# End-to-end runs of the real executable (bash; the h5py checks use /usr/bin/python3, override with
# DEM_H5PY_PYTHON). Each script prints one PASS/FAIL line per check and ends with "N passed, M failed";
# its files go to test_out/<name>.
function(dem_add_regression name script timeout)
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_out/${name})
  add_test(NAME regression.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/regression/${script} $<TARGET_FILE:ballast_dem>
                   ${CMAKE_BINARY_DIR}/test_out/${name})
  set_tests_properties(regression.${name} PROPERTIES ENVIRONMENT "${DEM_TEST_ENV};MPIEXEC=${MPIEXEC_EXECUTABLE}"
                       TIMEOUT ${timeout} PROCESSORS 2 LABELS regression WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
endfunction()
dem_add_regression(bad_input test_bad_input.sh 300)
dem_add_regression(kill_restart test_kill_restart.sh 300)
dem_add_regression(memory_scaling test_memory_scaling.sh 400)
dem_add_regression(bond_output test_bond_output.sh 300)
dem_add_regression(slurm test_slurm.sh 600)
dem_add_regression(bed_preparation test_bed_preparation.sh 1200)
dem_add_regression(postproc test_postproc.sh 600)
dem_add_regression(track_scene test_track_scene.sh 300)
dem_add_regression(scaling test_scaling.sh 600)
dem_add_regression(body_groups test_body_groups.sh 300)
# ParaView's XDMF reader on a glued stone bed's snapshots (skipped, exit 77, without pvpython).
dem_add_regression(paraview test_paraview.sh 600)
set_tests_properties(regression.paraview PROPERTIES SKIP_RETURN_CODE 77)
# 200 random mutations of valid inputs (options, particle, stone files and checkpoints): every one
# ends with exit 0, or 1 and a message, and leaves an earlier run's output folder intact (issue 21).
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_out/fuzz)
add_test(NAME regression.fuzz
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/fuzz_inputs.py $<TARGET_FILE:ballast_dem>
                 ${CMAKE_BINARY_DIR}/test_out/fuzz --cases 200)
set_tests_properties(regression.fuzz PROPERTIES ENVIRONMENT "${DEM_TEST_ENV};MPIEXEC=${MPIEXEC_EXECUTABLE}" TIMEOUT 600
                     PROCESSORS 2 LABELS regression WORKING_DIRECTORY ${CMAKE_BINARY_DIR})

# --- post-processing on synthetic data (python, no engine run) ---
# The settlement-law fitter recovers known laws within its own bands (issue 19); the reproduction
# scoring fails a row on a fabricated pair of runs where it must fail; the accuracy-vs-speed figure
# is redrawn from the report in the docs.
foreach(t settlement_laws score_reproduction accuracy_replot resolution_series)
  add_test(NAME postproc.${t} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/postproc/test_${t}.py)
  set_tests_properties(postproc.${t} PROPERTIES LABELS postproc TIMEOUT 300)
endforeach()
dem_add_regression(campaign test_campaign.sh 600)
