cmake_minimum_required(VERSION 3.22)
project(dfmrac VERSION 0.2.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DFMRAC_BUILD_TESTS "Build the test suite" ON)
option(DFMRAC_BUILD_BENCH "Build the benchmarks (when Google Benchmark is found)" ON)
option(DFMRAC_PYTHON "Build the Python module (when pybind11 is found)" ON)
option(DFMRAC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DFMRAC_FUZZ "Also build the libFuzzer targets (clang; implies the sanitizers; one build serves both)" OFF)
option(DFMRAC_MPI "Build the program with MPI for study, batch and margin (when MPI is found)" ON)
option(BUILD_SHARED_LIBS "Build libdfmrac as a shared library (the default is static)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(Ceres REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(GSL REQUIRED)
find_package(muparser 2.3 REQUIRED)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
if(BUILD_SHARED_LIBS)
  # The installed program finds the installed library beside it (the Python module sets its own).
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()

option(DFMRAC_WERROR "Treat the project's warnings as errors (CI)" OFF)
# The project's warnings, on its own targets only (not on what it is built into as a subproject).
function(dfmrac_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow $<$<BOOL:${DFMRAC_WERROR}>:-Werror>)
endfunction()
if(DFMRAC_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "DFMRAC_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++-14)")
endif()
if(DFMRAC_SANITIZE OR DFMRAC_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DFMRAC_FUZZ)
  # Coverage for libFuzzer in every object; only the fuzz_<name> programs link libFuzzer itself (the
  # sanitizer runtime answers the coverage hooks in the others, so the test suite runs in this build).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Version and commit recorded in every result folder.
execute_process(COMMAND git rev-parse --short HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE DFMRAC_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT DFMRAC_GIT_COMMIT)
  set(DFMRAC_GIT_COMMIT "unknown")
endif()
configure_file(include/dfmrac/version.hpp.in ${PROJECT_BINARY_DIR}/generated/dfmrac/version.hpp @ONLY)

# The library, by layer (docs/architecture.md): each layer includes only the layers above it.
set(DFMRAC_CORE linalg statistics sampling sensitivity fit executor interrupt)
set(DFMRAC_MODEL signals basis expressions problem)
set(DFMRAC_SIM simulator sampled controller kernel_terms step_response lanes tail_gradient instances/kernel_size_0 instances/kernel_size_1
    instances/kernel_size_2 instances/kernel_size_3 instances/kernel_size_dynamic)
set(DFMRAC_ANALYSIS bounds analysis bounds_analysis convergence loop)
set(DFMRAC_CONFIG toml_reader input_files schema scenario)
set(DFMRAC_OUTPUT io fingerprint plot)
set(DFMRAC_WORKFLOWS batch margin study study_figure study_sampling study_worst check tune/tune tune/tune_spec
    tune/tune_evaluate tune/tune_history tune/tune_search tune/tune_refine tune/tune_report tune/tune_parallel
    tune/tune_figure)
set(DFMRAC_SOURCES)
foreach(layer CORE MODEL SIM ANALYSIS CONFIG OUTPUT WORKFLOWS)
  string(TOLOWER ${layer} dir)
  foreach(unit ${DFMRAC_${layer}})
    list(APPEND DFMRAC_SOURCES src/dfmrac/${dir}/${unit}.cpp)
  endforeach()
endforeach()
# The lane kernel (src/dfmrac/sim/lanes.hpp) on x86-64: one file per instruction set, compiled for it
# with no floating-point contraction (a lane gives the scalar kernel's bytes); the library chooses at
# run time, so it still runs on any x86-64. (GCC 12 warns inside its own avx512fintrin.h, on
# _mm512_undefined_pd: GCC bug 105593; silenced for that file, with GCC.)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  find_path(XSIMD_INCLUDE_DIR xsimd/xsimd.hpp REQUIRED)
  set(DFMRAC_LANE_SOURCES src/dfmrac/sim/instances/lanes_avx2.cpp src/dfmrac/sim/instances/lanes_avx512.cpp)
  set_source_files_properties(src/dfmrac/sim/instances/lanes_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-ffp-contract=off")
  set_source_files_properties(src/dfmrac/sim/instances/lanes_avx512.cpp PROPERTIES COMPILE_OPTIONS
                              "-mavx512f;-mavx512dq;-ffp-contract=off;$<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized>;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
  list(APPEND DFMRAC_SOURCES ${DFMRAC_LANE_SOURCES})
  set(DFMRAC_HAVE_LANES ON)
endif()
add_library(dfmrac_lib ${DFMRAC_SOURCES})
# No contraction of a * b + c into one rounding anywhere, so that a build with -march=native (FMA) still
# gives the lanes' bytes and the same bytes as any other x86-64 build.
target_compile_options(dfmrac_lib PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
if(DFMRAC_HAVE_LANES)
  target_compile_definitions(dfmrac_lib PRIVATE DFMRAC_HAVE_LANES)
  target_include_directories(dfmrac_lib PRIVATE ${XSIMD_INCLUDE_DIR})
endif()
# Public headers (include/dfmrac/, installed whole) are the API; src/ holds the internal headers,
# which the library, the program, the tests and the benchmarks reach through dfmrac_internals.
target_include_directories(dfmrac_lib PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                           $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(dfmrac_lib PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX NLopt::nlopt Ceres::ceres
                      PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json GSL::gsl muparser::muparser)
dfmrac_warnings(dfmrac_lib)
set_target_properties(dfmrac_lib PROPERTIES OUTPUT_NAME dfmrac EXPORT_NAME dfmrac)
add_library(dfmrac::dfmrac ALIAS dfmrac_lib)
add_library(dfmrac_internals INTERFACE)  # in-tree users of the internal headers; not installed
target_include_directories(dfmrac_internals INTERFACE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(dfmrac_internals INTERFACE dfmrac_lib)

# The program: main.cpp and one file per command (apps/cli/commands/).
set(DFMRAC_COMMANDS simulate batch study margin tune plot check schema bounds loop)
list(TRANSFORM DFMRAC_COMMANDS PREPEND apps/cli/commands/)
list(TRANSFORM DFMRAC_COMMANDS APPEND .cpp)
add_executable(dfmrac apps/cli/main.cpp ${DFMRAC_COMMANDS})
target_include_directories(dfmrac PRIVATE ${PROJECT_SOURCE_DIR}/apps/cli)
dfmrac_warnings(dfmrac)
target_link_libraries(dfmrac PRIVATE dfmrac_internals CLI11::CLI11 nlohmann_json::nlohmann_json)
# MPI is the program's, not the library's: the library and its users never need it (docs/cluster.md).
if(DFMRAC_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # the C API, called from C++: not the deprecated C++ bindings
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    target_sources(dfmrac PRIVATE apps/cli/mpi_executor.cpp)
    target_link_libraries(dfmrac PRIVATE MPI::MPI_CXX)
    target_compile_definitions(dfmrac PRIVATE DFMRAC_HAVE_MPI)
  else()
    message(STATUS "dfmrac: MPI not found; the program is built without it")
    set(DFMRAC_MPI OFF)
  endif()
endif()

# The installed package: the library, include/dfmrac/ (the public headers) and the generated
# version.hpp, the program, and dfmracConfig.cmake with the exported target dfmrac::dfmrac. The
# internal headers under src/ are not installed.
install(DIRECTORY include/dfmrac DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/generated/dfmrac/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dfmrac)
install(TARGETS dfmrac_lib EXPORT dfmracTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS dfmrac RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT dfmracTargets NAMESPACE dfmrac:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dfmrac)
configure_package_config_file(cmake/dfmracConfig.cmake.in ${PROJECT_BINARY_DIR}/dfmracConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dfmrac)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/dfmracConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/dfmracConfig.cmake ${PROJECT_BINARY_DIR}/dfmracConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dfmrac)

# The Python module (pybind11 and numpy from Debian's packages, for Debian's /usr/bin/python3 unless
# Python_EXECUTABLE says otherwise); skipped with a message when pybind11 is missing.
if(DFMRAC_PYTHON AND NOT DFMRAC_FUZZ)
  # Position-independent whether or not pybind11 is found, so that installing it later (the test
  # command's packages after the main job's) adds the module without recompiling the library.
  set_target_properties(dfmrac_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python 3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND AND Python_FOUND)
    pybind11_add_module(dfmrac_python python/dfmrac_module.cpp)
    dfmrac_warnings(dfmrac_python)
    set_target_properties(dfmrac_python PROPERTIES OUTPUT_NAME dfmrac LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
    target_link_libraries(dfmrac_python PRIVATE dfmrac_internals tomlplusplus::tomlplusplus)
    # Installed where Debian's python3 looks under the prefix (/usr/local/lib/python3.X/dist-packages).
    set(DFMRAC_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
        CACHE STRING "Where cmake --install puts the Python module, relative to the prefix")
    if(BUILD_SHARED_LIBS)  # lib/pythonX.Y/dist-packages -> lib
      set_target_properties(dfmrac_python PROPERTIES INSTALL_RPATH "$ORIGIN/../..")
    endif()
    install(TARGETS dfmrac_python LIBRARY DESTINATION ${DFMRAC_PYTHON_INSTALL_DIR})
  else()
    message(STATUS "dfmrac: pybind11 or Python not found; the Python module is not built")
    set(DFMRAC_PYTHON OFF)
  endif()
endif()

if(DFMRAC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(DFMRAC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(DFMRAC_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "dfmrac: Google Benchmark not found; the benchmarks are not built")
  endif()
endif()
