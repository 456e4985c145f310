find_package(GTest REQUIRED)
include(GoogleTest)

set(DFMRAC_TESTS
  test_integrator test_linalg test_history test_signals test_laws test_simulator
  test_lyapunov_identity test_scenario test_bounds test_applicability test_step_check test_bounds_properties test_study test_io test_gtm test_tune
  test_reference test_law_rows test_kernel_identities test_adversaries test_metrics test_closed_forms test_tune_mapping test_sampling test_check test_executor test_schema test_remarks test_design_states test_own_plant test_controller test_concurrent test_l1 test_loop test_step_response test_sensitivity test_lanes test_tail_gradient)
foreach(t ${DFMRAC_TESTS})
  add_executable(${t} unit/${t}.cpp)
  dfmrac_warnings(${t})
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${t} PRIVATE dfmrac_internals tomlplusplus::tomlplusplus GTest::gtest_main)
  target_compile_definitions(${t} PRIVATE DFMRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60)
endforeach()
target_link_libraries(test_sampling PRIVATE GSL::gsl)  # the tests check quantiles against GSL's CDFs

# Properties over generated inputs (RapidCheck). A fixed seed, so that a run repeats; RC_PARAMS
# set in the environment overrides it (e.g. RC_PARAMS="seed=7 max_success=1000").
find_package(rapidcheck REQUIRED)
add_executable(test_properties unit/test_properties.cpp)
dfmrac_warnings(test_properties)
target_include_directories(test_properties PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_properties PRIVATE dfmrac_internals rapidcheck rapidcheck_gtest GTest::gtest_main)
target_compile_definitions(test_properties PRIVATE DFMRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(DEFINED ENV{RC_PARAMS})
  set(DFMRAC_RC_PARAMS "$ENV{RC_PARAMS}")
else()
  set(DFMRAC_RC_PARAMS "seed=20261224 max_success=100 verbose_progress=0")
endif()
gtest_discover_tests(test_properties DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "RC_PARAMS=${DFMRAC_RC_PARAMS}")

# No heap allocation per step: the kernel is compiled here with Eigen's runtime allocation
# guard on (a separate build of the sources, so no ODR clash with the library's instantiation).
add_executable(test_no_alloc unit/test_no_alloc.cpp
  ${PROJECT_SOURCE_DIR}/src/dfmrac/core/linalg.cpp ${PROJECT_SOURCE_DIR}/src/dfmrac/model/signals.cpp
  ${PROJECT_SOURCE_DIR}/src/dfmrac/model/basis.cpp ${PROJECT_SOURCE_DIR}/src/dfmrac/model/problem.cpp
  ${PROJECT_SOURCE_DIR}/src/dfmrac/model/expressions.cpp ${PROJECT_SOURCE_DIR}/src/dfmrac/sim/controller.cpp
  ${PROJECT_SOURCE_DIR}/src/dfmrac/config/scenario.cpp ${PROJECT_SOURCE_DIR}/src/dfmrac/config/toml_reader.cpp
  ${PROJECT_SOURCE_DIR}/src/dfmrac/config/schema.cpp ${PROJECT_SOURCE_DIR}/src/dfmrac/sim/kernel_terms.cpp
  ${PROJECT_SOURCE_DIR}/src/dfmrac/config/input_files.cpp ${PROJECT_SOURCE_DIR}/src/dfmrac/core/interrupt.cpp)
target_include_directories(test_no_alloc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/generated)
target_compile_definitions(test_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC DFMRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The guard is an eigen_assert: keep it armed in Release too (-UNDEBUG), else this test cannot fail there.
target_compile_options(test_no_alloc PRIVATE -UNDEBUG)
target_link_libraries(test_no_alloc PRIVATE Eigen3::Eigen tomlplusplus::tomlplusplus muparser::muparser GTest::gtest_main)
dfmrac_warnings(test_no_alloc)
gtest_discover_tests(test_no_alloc DISCOVERY_TIMEOUT 60)

# The bad-input catalogue: exit codes, one-line messages, no files left behind.
add_test(NAME bad_input_catalogue COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_inputs.sh $<TARGET_FILE:dfmrac> ${PROJECT_SOURCE_DIR})

# Crash safety: SIGKILL part-way, no final files, resume to byte-identical results.
add_test(NAME crash_resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/crash_resume.sh $<TARGET_FILE:dfmrac> ${PROJECT_SOURCE_DIR})

# The fuzz targets' seed corpus and regressions, replayed (tests/fuzz; scripts/dev/fuzz.sh fuzzes).
add_subdirectory(fuzz)

# Reproducibility through the command line: repeats and 1 / 2 threads give identical bytes.
add_test(NAME reproducible_outputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/reproducible.sh $<TARGET_FILE:dfmrac> ${PROJECT_SOURCE_DIR})

# Trustworthy outputs (issue 10): claims, plot step without a shell, CSV, interrupts, resumes.
add_test(NAME trust_outputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/trust_outputs.sh $<TARGET_FILE:dfmrac> ${PROJECT_SOURCE_DIR})
# Nothing lost, nothing false (issue 30): outputs never replace inputs, no symlinked folders, no number without a run.
add_test(NAME no_false_results COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/no_false_results.sh $<TARGET_FILE:dfmrac> ${PROJECT_SOURCE_DIR})

# The tutorial's numbers are what its commands give (issue 31; sections 2 and 7).
add_test(NAME tutorial_numbers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/tutorial_numbers.sh $<TARGET_FILE:dfmrac> ${PROJECT_SOURCE_DIR})

# dfmrac plot: PNG/SVG/PDF figures, legends, divergence marks, refusals (needs gnuplot).
add_test(NAME plot_command COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/plot.sh $<TARGET_FILE:dfmrac> ${PROJECT_SOURCE_DIR})
add_test(NAME default_figures COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/figures.sh $<TARGET_FILE:dfmrac> ${PROJECT_SOURCE_DIR})

# The program under MPI, 2 ranks (issue 12): the one-process bytes, a killed rank, SIGTERM, errors.
if(DFMRAC_MPI AND MPIEXEC_EXECUTABLE)
  add_test(NAME mpi_two_ranks COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/mpi.sh $<TARGET_FILE:dfmrac> ${PROJECT_SOURCE_DIR}
           ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi_two_ranks PROPERTIES TIMEOUT 1200 RUN_SERIAL TRUE COST 300)
endif()
# The longest tests first (CTest runs them in descending COST), so that a parallel run does not end
# on one of them with the other cores idle; a build's own timings replace these once it has run.
set_tests_properties(bad_input_catalogue crash_resume reproducible_outputs trust_outputs tutorial_numbers
                     PROPERTIES COST 100)

# The committed reference trajectories are what tests/reference/reference.py computes (never
# edited by hand). Needs Debian's Python 3 (standard library only).
find_program(DFMRAC_REFERENCE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(DFMRAC_REFERENCE_PYTHON)
  add_test(NAME reference_files_regenerate COMMAND ${DFMRAC_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/reference/reference.py --check)
  add_test(NAME wing_rock_reference_regenerates COMMAND ${DFMRAC_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/reference/wing_rock/wing_rock.py --check)
  add_test(NAME cl_mrac_reference_regenerates COMMAND ${DFMRAC_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/reference/cl_mrac/cl_mrac.py --check)
  add_test(NAME l1_reference_regenerates COMMAND ${DFMRAC_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/reference/l1/l1.py --check)
endif()

# The project under add_subdirectory records its own commit (PROJECT_SOURCE_DIR, not CMAKE_SOURCE_DIR).
# The lane kernel's wide-instruction objects share no symbol with the rest (tests/packaging/lanes_isolation.sh).
# Not in a sanitizer build, whose instrumentation adds its own shared data to every object (clang's
# -fsanitize=function, the type information of function types): the Release gate checks it.
if(DFMRAC_HAVE_LANES AND NOT DFMRAC_SANITIZE AND NOT DFMRAC_FUZZ)
  add_test(NAME lanes_isolation COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packaging/lanes_isolation.sh
                                        ${PROJECT_BINARY_DIR}/CMakeFiles/dfmrac_lib.dir)
endif()
add_test(NAME cmake_subproject COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packaging/cmake_subproject.sh ${PROJECT_SOURCE_DIR})

# The installed package: an outside project builds with find_package(dfmrac) and runs a scenario.
add_test(NAME install_consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packaging/install_consumer.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})

# The Python module against the program's outputs (pytest, Debian's python3; no cache files written).
if(DFMRAC_PYTHON)
  add_test(NAME python_module COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(python_module PROPERTIES ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;DFMRAC_PROGRAM=$<TARGET_FILE:dfmrac>")
  # The examples and the user guide notebook (matplotlib, pandas, jupyter-nbconvert with ipykernel).
  find_program(DFMRAC_NBCONVERT jupyter-nbconvert)
  if(DFMRAC_NBCONVERT)
    add_test(NAME python_examples COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/examples.sh ${Python_EXECUTABLE}
             ${PROJECT_SOURCE_DIR} ${DFMRAC_NBCONVERT})
    set_tests_properties(python_examples PROPERTIES ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  else()
    message(STATUS "jupyter-nbconvert not found: the python_examples test is not built (scripts/dev/deps.sh installs it)")
  endif()
endif()
