cmake_minimum_required(VERSION 3.20)
project(ballastdem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DEM_ENABLE_SANITIZERS "Build with AddressSanitizer and UBSan" OFF)
option(DEM_BUILD_TESTS "Build the GoogleTest/ctest suite" ON)
option(DEM_ARCH_NATIVE "Optimise for the build machine's CPU (-march=native); off for heterogeneous clusters" ON)
set(DEM_TEST_MAX_NP 8 CACHE STRING "Largest rank count used by the MPI tests (more ranks than cores run oversubscribed)")

# ---- dependencies (all from Debian packages) -------------------------------
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(PkgConfig REQUIRED)
pkg_search_module(PETSC REQUIRED IMPORTED_TARGET PETSc petsc)
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "ballastdem needs a parallel HDF5 (Debian: libhdf5-openmpi-dev); found a serial one: ${HDF5_C_INCLUDE_DIRS}")
endif()
find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY metis REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Warnings for project code only (dependencies come in as SYSTEM includes).
set(DEM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)
# No contraction into FMA: a vectorised loop body and its scalar remainder must round alike, so that
# a body gives the same bits wherever it sits in a rank's arrays (bitwise rank-count invariance).
list(APPEND DEM_WARNINGS -ffp-contract=off -fno-math-errno -fopenmp-simd)
if(DEM_ARCH_NATIVE)
  list(APPEND DEM_WARNINGS -march=native)
endif()
set(DEM_SANITIZE_FLAGS "")
if(DEM_ENABLE_SANITIZERS)
  set(DEM_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer)
endif()

function(dem_target_defaults tgt)
  target_compile_options(${tgt} PRIVATE ${DEM_WARNINGS} ${DEM_SANITIZE_FLAGS})
  target_link_options(${tgt} PRIVATE ${DEM_SANITIZE_FLAGS})
  target_include_directories(${tgt} PUBLIC ${PROJECT_SOURCE_DIR}/include)
endfunction()

# ---- dem_physics: formulas only. It links Eigen and nothing else, so an
# #include <mpi.h> or <petsc.h> in physics/ fails to build.
add_library(dem_physics STATIC
  src/physics/contact_law.cpp
  src/physics/wall_geometry.cpp
  src/physics/wall.cpp
  src/physics/timestep.cpp
)
dem_target_defaults(dem_physics)
target_link_libraries(dem_physics PUBLIC Eigen3::Eigen)

# Every physics header compiles alone, with Eigen and nothing else on the include path: one
# generated translation unit per header (an #include <mpi.h> or <petscsys.h>, or a header that
# needs another one it does not include, fails the build).
file(GLOB DEM_PHYSICS_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/dem/physics/*.hpp)
set(DEM_HEADER_UNITS "")
foreach(h IN LISTS DEM_PHYSICS_HEADERS)
  get_filename_component(stem ${h} NAME_WE)
  set(unit ${CMAKE_BINARY_DIR}/header_alone/physics_${stem}.cpp)
  file(CONFIGURE OUTPUT ${unit} CONTENT "#include \"dem/physics/${stem}.hpp\"\n")
  list(APPEND DEM_HEADER_UNITS ${unit})
endforeach()
add_library(dem_physics_headers_alone OBJECT ${DEM_HEADER_UNITS})
dem_target_defaults(dem_physics_headers_alone)
target_link_libraries(dem_physics_headers_alone PRIVATE Eigen3::Eigen)

# ---- dem_shapes: stone templates (meshes, STL, hulls, generator, sphere filling). Eigen only.
add_library(dem_shapes STATIC
  src/shapes/mesh.cpp
  src/shapes/stl.cpp
  src/shapes/convex_hull.cpp
  src/shapes/stone_generator.cpp
  src/shapes/sphere_fill.cpp
  src/shapes/stone_template.cpp
  src/shapes/gradation.cpp
  src/shapes/bed_insertion.cpp
  src/shapes/track_profile.cpp
)
dem_target_defaults(dem_shapes)
target_link_libraries(dem_shapes PUBLIC Eigen3::Eigen)

# ---- dem: the parallel engine ------------------------------------------------
# The code version (git describe) every output file records, refreshed at every build.
set(DEM_VERSION_CPP ${CMAKE_BINARY_DIR}/generated/code_version.cpp)
add_custom_target(dem_code_version ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${DEM_VERSION_CPP} -P ${PROJECT_SOURCE_DIR}/cmake/code_version.cmake
  BYPRODUCTS ${DEM_VERSION_CPP}
  COMMENT "code version")
add_library(dem STATIC
  ${DEM_VERSION_CPP}
  src/io/provenance.cpp
  src/core/body_store.cpp
  src/core/pebble_store.cpp
  src/util/error.cpp
  src/util/log_events.cpp
  src/util/fixed_point.cpp
  src/io/options.cpp
  src/io/options_files.cpp
  src/io/option_table.cpp
  src/io/option_values.cpp
  src/io/particle_input.cpp
  src/io/hdf5_util.cpp
  src/io/output.cpp
  src/io/xdmf.cpp
  src/io/checkpoint.cpp
  src/parallel/decomposition.cpp
  src/parallel/exchange.cpp
  src/parallel/halo.cpp
  src/parallel/migration.cpp
  src/neighbor/pair_list.cpp
  src/neighbor/bond_list.cpp
  src/app/walls.cpp
  src/app/train_loading.cpp
  src/app/track.cpp
  src/app/bonding.cpp
  src/app/sleeper_faces.cpp
  src/app/contact_census.cpp
  src/app/simulation.cpp
  src/app/setup.cpp
  src/app/neighbor_rebuild.cpp
  src/app/time_step.cpp
  src/app/bed_report.cpp
  src/app/integrator.cpp
  src/app/forces.cpp
  src/app/run_totals.cpp
  src/app/output_driver.cpp
  src/app/progress.cpp
  src/app/progress_table.cpp
  src/app/energy.cpp
  src/app/modules/bed_rest.cpp
  src/app/run_options.cpp
  src/app/modules/clumps.cpp
  src/app/modules/contact_options.cpp
  src/app/modules/sleeper_options.cpp
  src/app/modules/train_options.cpp
  src/app/modules/track_options.cpp
  src/app/modules/glue_options.cpp
  src/app/modules/body_group_options.cpp
  src/app/modules/local_damping.cpp
  src/app/modules/pair_contacts.cpp
  src/app/modules/wall_contacts.cpp
  src/app/modules/glue_bonds.cpp
  src/app/modules/glue_bond_forces.cpp
  src/app/modules/load_case.cpp
  src/app/modules/sleeper_report.cpp
  src/app/modules/track_report.cpp
  src/app/modules/body_groups.cpp
)
dem_target_defaults(dem)
add_dependencies(dem dem_code_version)
target_include_directories(dem SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS} ${METIS_INCLUDE_DIR})
target_compile_definitions(dem PUBLIC ${HDF5_C_DEFINITIONS})
target_link_libraries(dem PUBLIC dem_physics dem_shapes MPI::MPI_CXX PkgConfig::PETSC ${HDF5_C_LIBRARIES} ${METIS_LIBRARY})

add_executable(ballast_dem src/app/main.cpp)
dem_target_defaults(ballast_dem)
target_link_libraries(ballast_dem PRIVATE dem)

# Stone templates from the generator or from scanned STL files (serial tool, docs/stones.md).
add_executable(ballast_templates src/tools/make_templates.cpp)
dem_target_defaults(ballast_templates)
target_link_libraries(ballast_templates PRIVATE dem_shapes)
# Random non-overlapping insertion of the stones into the box: the stone file the engine reads.
add_executable(ballast_bed src/tools/make_bed.cpp)
dem_target_defaults(ballast_bed)
target_link_libraries(ballast_bed PRIVATE dem_shapes)

# The scene of a straight track section: sleepers, bed profile, spherical ballast (docs/track.md).
add_executable(ballast_track src/tools/make_track.cpp)
dem_target_defaults(ballast_track)
target_link_libraries(ballast_track PRIVATE dem_shapes)

# METIS partition quality of a large generated track at 2-1024 parts, offline (docs/scaling.md).
add_executable(ballast_partition src/tools/partition_quality.cpp src/tools/partition_scene.cpp)
dem_target_defaults(ballast_partition)
target_link_libraries(ballast_partition PRIVATE dem)

if(DEM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(mpi_tests)
endif()
