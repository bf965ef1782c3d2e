find_package(doctest REQUIRED)
add_executable(foamjam_tests
  test_main.cpp
  test_forces.cpp
  test_scene.cpp
  test_engine.cpp
  test_analysis.cpp
  test_integrators.cpp
  test_hard_cases.cpp
  test_drive.cpp
  test_domain.cpp
  test_geometries.cpp
  test_neighbours.cpp
  test_sweep.cpp
  test_h5md.cpp
  test_triangulation.cpp
  test_interrupts.cpp
  test_frame_fields.cpp
  test_compress.cpp
  test_prepare.cpp
  test_lees_edwards.cpp
  test_from_frame.cpp
  test_hopper.cpp
)
target_link_libraries(foamjam_tests PRIVATE foamjam_core doctest::doctest)
target_compile_definitions(foamjam_tests PRIVATE FOAMJAM_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# Every unit test runs twice: one and two OpenMP threads.
foreach(nt 1 2)
  add_test(NAME unit_threads${nt} COMMAND foamjam_tests)
  set_tests_properties(unit_threads${nt} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=${nt}")
endforeach()

# Command-line behaviour (bad input, outputs, 1-vs-2-thread identical files).
foreach(nt 1 2)
  add_test(NAME cli_threads${nt}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:foamjam> ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(cli_threads${nt} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=${nt}")
endforeach()

# Sweep runner (expansion, validation, thread identity, kill and resume).
add_test(NAME sweep_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_sweep.sh $<TARGET_FILE:foamjam> ${CMAKE_CURRENT_SOURCE_DIR})

# Faults and bad input: the broken-input corpus, broken HDF5, disk full,
# busy output, checkpoints with SIGKILL / SIGTERM and --resume.
# Outputs: the summary table against the CSV, each domain's box labels,
# units, the obstacle's force (tests/cli/test_outputs.sh).
add_test(NAME outputs_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_outputs.sh $<TARGET_FILE:foamjam> ${CMAKE_CURRENT_SOURCE_DIR})
# Every file path, scene key, flag and subcommand README.md, REPRODUCTION.md,
# BENCHMARKS.md and docs/ name exists, and nothing cites a file outside the repository.
add_test(NAME doc_refs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_doc_refs.py $<TARGET_FILE:foamjam> ${PROJECT_SOURCE_DIR})
add_test(NAME export_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_export.sh $<TARGET_FILE:foamjam> ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME plots_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_plots.sh $<TARGET_FILE:foamjam> ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME faults_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_faults.sh $<TARGET_FILE:foamjam> ${CMAKE_CURRENT_SOURCE_DIR})

# Interrupts: SIGINT in FIRE, a run with and without checkpoints, an
# unjamming probe, a ramp stage and a sweep job; --resume without a
# checkpoint; the resumed run's report.
add_test(NAME interrupts_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_interrupts.sh $<TARGET_FILE:foamjam> ${CMAKE_CURRENT_SOURCE_DIR})

# The engine's compile flags: the determinism flags in every file, CGAL's
# -frounding-math in its own file only.
add_test(NAME build_flags COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_build_flags.py ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})

# The code's shape: files in src/ at most 600 lines, functions at most 80
# but the ones docs/architecture.md lists with their reason.
add_test(NAME code_shape COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_code_shape.py ${PROJECT_SOURCE_DIR})

if(FOAMJAM_MPI)
  add_test(NAME sweep_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_mpi.sh $<TARGET_FILE:foamjam>)
endif()

# REPRODUCTION.md's claims table: every number against the committed CSV it
# names, with planted faults (a wrong number, a changed CSV value, a missing
# CSV, a typed number) that must each fail the check.
add_test(NAME reproduction_table COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_reproduce.py table ${PROJECT_SOURCE_DIR})
# plots/reproduce.sh --quick end to end (every sweep of the table reduced,
# the CSVs, the figures, the table): about 70 s of 200-bubble runs.
# Not in the sanitizer build: it runs no code path the other tests do not,
# and ~560 instrumented runs would take most of CI's budget.
if(NOT FOAMJAM_SANITIZE)
  add_test(NAME reproduce_quick COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_reproduce.py quick $<TARGET_FILE:foamjam> ${PROJECT_SOURCE_DIR})
endif()
