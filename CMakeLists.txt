cmake_minimum_required(VERSION 3.20)
project(foamjam VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# tests/cli/test_build_flags.py reads the compile commands.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(FOAMJAM_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(FOAMJAM_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(FOAMJAM_NATIVE "Tune for the build machine (-march=native)" ON)
option(FOAMJAM_MPI "Distribute sweeps over MPI ranks (Debian's OpenMPI)" OFF)
set(FOAMJAM_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")
if(FOAMJAM_SANITIZE)
  add_compile_options(-fsanitize=${FOAMJAM_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${FOAMJAM_SANITIZE})
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# CGAL (header-only in Debian 12's libcgal-dev 5.5) for the power
# triangulation of analysis.neighbour_changes; only
# src/analysis/triangulation.cpp includes it, and it is compiled in a
# library of its own (foamjam_triangulation below): CGAL's target adds
# -frounding-math, which its interval arithmetic needs, but which in every
# other file stops GCC from if-converting the integrators' SIMD loops
# (they stay scalar, BENCHMARKS.md "Cost of a domain").
find_package(CGAL 5 REQUIRED)

# Determinism: no FMA contraction, no fast-math (see docs/determinism.md).
set(FOAMJAM_FP_FLAGS -ffp-contract=off -fno-fast-math -fno-math-errno)
set(FOAMJAM_WARN -Wall -Wextra -Wpedantic -Wshadow -Wno-unknown-pragmas)

add_library(foamjam_core STATIC
  src/scene/scene_json.cpp
  src/scene/scene.cpp
  src/geometry/domain.cpp
  src/geometry/neighbours.cpp
  src/forces/force_field.cpp
  src/integrators/integrators.cpp
  src/model/system.cpp
  src/model/outlet.cpp
  src/model/prepare.cpp
  src/io/h5md_writer.cpp
  src/io/h5_checkpoint.cpp
  src/io/h5_read.cpp
  src/io/sweep_merge.cpp
  src/io/export.cpp
  src/sim/time_loop.cpp
  src/sim/run.cpp
  src/sim/unjam.cpp
  src/sim/compress.cpp
  src/sim/from_frame.cpp
  src/report/analyze.cpp
  src/report/jamming_across.cpp
  src/report/hopper_across.cpp
  src/scene/sweep_json.cpp
  src/sweep/sweep.cpp
  src/core/interrupt.cpp
  src/analysis/signal.cpp
  src/analysis/analyses.cpp
  src/analysis/autocorrelation.cpp
  src/analysis/contacts.cpp
  src/analysis/drive_balance.cpp
  src/analysis/field.cpp
  src/analysis/fits.cpp
  src/analysis/jam.cpp
  src/analysis/neighbour_changes.cpp
  src/analysis/profiles.cpp
  src/analysis/shear.cpp
  src/analysis/bulk_shear.cpp
  src/analysis/outflow.cpp
  src/analysis/spectrum.cpp
  src/analysis/stored.cpp
  src/analysis/stress.cpp
  src/analysis/frame_fields.cpp
  src/analysis/contact_number.cpp
  src/analysis/msd.cpp
)
add_library(foamjam_triangulation STATIC src/analysis/triangulation.cpp)
target_include_directories(foamjam_triangulation PRIVATE include)
target_compile_options(foamjam_triangulation PRIVATE ${FOAMJAM_WARN} ${FOAMJAM_FP_FLAGS})
target_link_libraries(foamjam_triangulation PRIVATE CGAL::CGAL)
target_include_directories(foamjam_core PUBLIC include PRIVATE src)
target_compile_options(foamjam_core PRIVATE ${FOAMJAM_WARN})
target_compile_options(foamjam_core PUBLIC ${FOAMJAM_FP_FLAGS})
if(FOAMJAM_NATIVE)
  target_compile_options(foamjam_core PUBLIC -march=native)
endif()
target_compile_definitions(foamjam_core PUBLIC EIGEN_DONT_PARALLELIZE
  FOAMJAM_VERSION="${PROJECT_VERSION}")
target_link_libraries(foamjam_core
  PUBLIC OpenMP::OpenMP_CXX Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json HDF5::HDF5 PkgConfig::FFTW3 foamjam_triangulation)

if(FOAMJAM_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(foamjam_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(foamjam_core PUBLIC FOAMJAM_MPI)
endif()

add_executable(foamjam src/apps/foamjam.cpp)
target_compile_options(foamjam PRIVATE ${FOAMJAM_WARN})
target_link_libraries(foamjam PRIVATE foamjam_core CLI11::CLI11)
set_target_properties(foamjam PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(FOAMJAM_BENCH)
  add_subdirectory(bench)
endif()
if(FOAMJAM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
